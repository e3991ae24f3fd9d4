// Colliders (the CPU's sph_core::collider, in f32): the scene's shapes as signed distances in
// the fluid's frame, the swept move with its slide and push-out, the velocity response, and
// the momentum each body gets, summed exactly with integer atomics. Included after common.glsl
// by the passes that move particles, in the variants with colliders (COLLIDERS).
#ifndef SPH_COLLIDERS
#define SPH_COLLIDERS

layout(set = 0, binding = BINDING_COLLIDERS, std430) readonly buffer CollidersBuffer { ColliderBlock colliders[]; };
layout(set = 0, binding = BINDING_COLLIDER_TABLE, std430) readonly buffer ColliderTableBuffer { vec4 collider_table[]; };
layout(set = 0, binding = BINDING_BODY_PUSHES, std430) buffer BodyPushesBuffer { uint body_pushes[]; };
#ifdef DISTANCE_GRIDS
layout(set = 0, binding = BINDING_DISTANCE_GRIDS, std430) readonly buffer DistanceGridsBuffer { float distance_grids[]; };
#endif

#if COLLIDER_CULLING
// The colliders near this workgroup's particles, as a bit per collider (ascending order, as the
// CPU visits them): the passes run in the neighbour-search order, sorted by cell, so a
// workgroup's particles are close together and most colliders are far from all of them.
shared uint near_colliders[(MAX_COLLIDERS + 31u) / 32u];
// The workgroup's box, as order-preserving uint keys of its corners' floats.
shared uint group_lo[DIM];
shared uint group_hi[DIM];

// A float as a uint that orders as the float does (negatives flipped), for atomicMin/Max.
uint ordered_key(float f) {
    uint bits = floatBitsToUint(f);
    return (bits & 0x80000000u) != 0u ? ~bits : bits | 0x80000000u;
}

float ordered_value(uint key) {
    return uintBitsToFloat((key & 0x80000000u) != 0u ? key & 0x7FFFFFFFu : ~key);
}

// Every thread of the workgroup calls this before it may return (it has barriers): the
// colliders whose bounding spheres come within reach of the box of every running thread's
// segment a-b grown by its `reach`.
void find_near_colliders(bool running, VEC a, VEC b, float reach) {
    uint t = gl_LocalInvocationID.x;
    if (t < DIM) {
        group_lo[t] = 0xFFFFFFFFu;
        group_hi[t] = 0u;
    }
    for (uint w = t; w < (MAX_COLLIDERS + 31u) / 32u; w += WORKGROUP_SIZE) {
        near_colliders[w] = 0u;
    }
    barrier();
    if (running) {
        VEC lo = min(a, b) - reach;
        VEC hi = max(a, b) + reach;
        for (int axis = 0; axis < DIM; ++axis) {
            atomicMin(group_lo[axis], ordered_key(lo[axis]));
            atomicMax(group_hi[axis], ordered_key(hi[axis]));
        }
    }
    barrier();
    if (group_hi[0] != 0u) {
        VEC lo;
        VEC hi;
        for (int axis = 0; axis < DIM; ++axis) {
            lo[axis] = ordered_value(group_lo[axis]);
            hi[axis] = ordered_value(group_hi[axis]);
        }
        for (uint k = t; k < params.collider_count; k += WORKGROUP_SIZE) {
            VEC c = colliders[k].centre.AXES;
            float radius = colliders[k].centre.w;
            if (isinf(radius) || length(c - clamp(c, lo, hi)) <= radius) {
                atomicOr(near_colliders[k / 32u], 1u << (k % 32u));
            }
        }
    }
    barrier();
}

// Visits the colliders find_near_colliders found, in ascending order.
#define FOR_EACH_NEAR_COLLIDER(k)                                                              \
    for (uint w_ = 0u; w_ < (params.collider_count + 31u) / 32u; ++w_)                         \
        for (uint bits_ = near_colliders[w_]; bits_ != 0u; bits_ &= bits_ - 1u) {               \
            uint k = w_ * 32u + uint(findLSB(bits_));
#else
// Few colliders (COLLIDER_CULLING off): every thread visits them all. That costs less than the
// workgroup's cull, whose barriers alone make a software device run a whole pass slower.
void find_near_colliders(bool running, VEC a, VEC b, float reach) {
}

#define FOR_EACH_NEAR_COLLIDER(k) for (uint k = 0u; k < params.collider_count; ++k) {
#endif
#define END_FOR_EACH_NEAR_COLLIDER }

// r applied to v, or its inverse: an angle's (cos, sin) in 2D, a quaternion in 3D.
VEC rotate_by(vec4 r, VEC v, bool inverse) {
#if DIM == 3
    vec3 u = inverse ? -r.xyz : r.xyz;
    vec3 t = 2.0 * cross(u, v);
    return v + r.w * t + cross(u, t);
#else
    float s = inverse ? -r.y : r.y;
    return vec2(r.x * v.x - s * v.y, s * v.x + r.x * v.y);
#endif
}

float segment_distance(VEC a, VEC b, VEC q) {
    VEC ab = b - a;
    VEC aq = q - a;
    float t = clamp(dot(aq, ab) / max(dot(ab, ab), 1e-30), 0.0, 1.0);
    return length(aq - ab * t);
}

#ifdef DISTANCE_GRIDS
// Grid c's field from entry `first` (a value per point, x fastest) interpolated at q clamped
// to the grid's box; in `outside`, how far q is from the box.
float grid_value(ColliderBlock c, uint first, VEC q, out float outside) {
    VEC u = (q - c.extents.AXES) / c.extents.w;
    VEC last = VEC(c.grid_size.AXES) - 1.0;
    VEC clamped = clamp(u, VEC(0.0), last);
    outside = length(u - clamped) * c.extents.w;
    VEC base = min(floor(clamped), last - 1.0);
    VEC f = clamped - base;
    uint nx = c.grid_size.x;
    uint at = first + uint(base.x) + nx * uint(base.y);
#if DIM == 3
    uint layer = nx * c.grid_size.y;
    at += layer * uint(base.z);
    float low = mix(mix(distance_grids[at], distance_grids[at + 1u], f.x),
                    mix(distance_grids[at + nx], distance_grids[at + nx + 1u], f.x), f.y);
    at += layer;
    float high = mix(mix(distance_grids[at], distance_grids[at + 1u], f.x),
                     mix(distance_grids[at + nx], distance_grids[at + nx + 1u], f.x), f.y);
    return mix(low, high, f.z);
#else
    return mix(mix(distance_grids[at], distance_grids[at + 1u], f.x),
               mix(distance_grids[at + nx], distance_grids[at + nx + 1u], f.x), f.y);
#endif
}

// A distance grid's value at q (sph_core's DistanceGrid::distance): interpolated between its
// points, and outside its box that of the box's nearest point plus the way to it.
float grid_distance(ColliderBlock c, VEC q) {
    float outside;
    float inside = grid_value(c, c.first_entry, q, outside);
    return inside + outside;
}

// A distance grid's share correction at q (DistanceGrid::share_correction): its values follow
// the grid's distances.
float grid_share_correction(ColliderBlock c, VEC q) {
    uint points = c.grid_size.x * c.grid_size.y;
#if DIM == 3
    points *= c.grid_size.z;
#endif
    float outside;
    return grid_value(c, c.first_entry + points, q, outside);
}
#endif

// The signed distance at q (in the shape's frame) of the shape `c`, negative inside.
float shape_distance(ColliderBlock c, VEC q) {
#ifdef DISTANCE_GRIDS
    if (c.kind == SHAPE_GRID) {
        return grid_distance(c, q);
    }
#endif
    vec4 e = c.extents;
    if (c.kind == SHAPE_BALL) {
        return length(q) - e.x;
    }
    if (c.kind == SHAPE_BOX) {
        VEC d = abs(q) - e.AXES;
        float inside = d.x;
        for (int axis = 1; axis < DIM; ++axis) {
            inside = max(inside, d[axis]);
        }
        return length(max(d, VEC(0.0))) + min(inside, 0.0);
    }
    if (c.kind == SHAPE_CAPSULE) {
        VEC p = q;
        p.y -= clamp(q.y, -e.y, e.y);
        return length(p) - e.x;
    }
    if (c.kind == SHAPE_CYLINDER) {
#if DIM == 3
        float radial = length(q.xz) - e.x;
#else
        float radial = abs(q.x) - e.x;
#endif
        float axial = abs(q.y) - e.y;
        return min(max(radial, axial), 0.0) + length(max(vec2(radial, axial), vec2(0.0)));
    }
    if (c.kind == SHAPE_HALF_SPACE) {
        return dot(e.AXES, q) - e.w;
    }
    uint first = c.first_entry;
    uint last = c.first_entry + c.entry_count;
    if (c.kind == SHAPE_CONVEX_HULL) {
        float d = -3.0e38;
        for (uint k = first; k < last; ++k) {
            d = max(d, dot(collider_table[k].AXES, q) - collider_table[k].w);
        }
        return d;
    }
    if (c.kind == SHAPE_SEGMENTS) {
        float d = 3.0e38;
        for (uint k = first; k + 1u < last; k += 2u) {
            d = min(d, segment_distance(collider_table[k].AXES, collider_table[k + 1u].AXES, q));
        }
        return d;
    }
    // SHAPE_POLYGON (2D): the nearest edge, negative where a ray towards +y crosses the
    // outline an odd number of times.
    float nearest = 3.0e38;
    bool inside = false;
    for (uint k = first; k < last; ++k) {
        VEC a = collider_table[k].AXES;
        VEC b = collider_table[k + 1u < last ? k + 1u : first].AXES;
        nearest = min(nearest, segment_distance(a, b, q));
        if ((a.x <= q.x) != (b.x <= q.x)) {
            float y = a.y + (q.x - a.x) * (b.y - a.y) / (b.x - a.x);
            if (y > q.y) {
                inside = !inside;
            }
        }
    }
    return inside ? -nearest : nearest;
}

// Collider k's signed distance at x (fluid frame).
float collider_distance(uint k, VEC x) {
    ColliderBlock c = colliders[k];
    return shape_distance(c, rotate_by(c.rotation, x - c.centre.AXES, true));
}

// The outward unit normal at x: the distance's central differences; where they vanish (the
// centre of a symmetric shape), away from the shape's centre, and at the centre itself up (-y
// in 2D, where y grows down; +y in 3D), as the CPU's `Collider::normal`.
VEC collider_normal(uint k, VEC x) {
    float step = NORMAL_STEP_FRACTION * params.smoothing_radius;
    VEC g = VEC(0.0);
    for (int axis = 0; axis < DIM; ++axis) {
        VEC e = VEC(0.0);
        e[axis] = step;
        g[axis] = collider_distance(k, x + e) - collider_distance(k, x - e);
    }
    float len = length(g);
    if (len > 0.0) {
        return g / len;
    }
    VEC out_of_centre = x - colliders[k].centre.AXES;
    if (dot(out_of_centre, out_of_centre) > 0.0) {
        return normalize(out_of_centre);
    }
    VEC up = VEC(0.0);
#if DIM == 3
    up.y = 1.0;
#else
    up.y = -1.0;
#endif
    return up;
}

// Collider k's body's velocity at x.
VEC collider_velocity_at(uint k, VEC x) {
    ColliderBlock c = colliders[k];
    VEC r = x - c.centre_of_mass.AXES;
#if DIM == 3
    return c.linear_velocity.xyz + cross(c.angular_velocity.xyz, r);
#else
    return c.linear_velocity.xy + c.angular_velocity.z * vec2(-r.y, r.x);
#endif
}

// Whether the segment a-b passes within `reach` of collider k's bounding sphere (its radius in
// the centre's w).
bool collider_near(uint k, VEC a, VEC b, float reach) {
    float radius = colliders[k].centre.w;
    return isinf(radius) || segment_distance(a, b, colliders[k].centre.AXES) <= radius + reach;
}

// The fraction of the move from a by delta (length len > 0) made before entering collider
// k's skin: sphere tracing, at least a margin a step; a step that ends in the skin moving
// inwards stops the move, one moving along or out of it goes on.
float collider_sweep(uint k, VEC a, VEC delta, float len, float margin) {
    float t = 0.0;
    for (int i = 0; i < MAX_SWEEP_STEPS; ++i) {
        VEC p = a + delta * t;
        float d = collider_distance(k, p) - margin;
        if (d <= 0.0 && dot(collider_normal(k, p), delta) < 0.0) {
            return t;
        }
        t += max(d, margin) / len;
        if (t >= 1.0) {
            return 1.0;
        }
    }
    return t;
}

// The first contact of the move from a by delta: its fraction, and the collider (or -1).
float first_contact(VEC a, VEC delta, float margin, out int hit) {
    float len = length(delta);
    float first = 1.0;
    hit = -1;
    if (len > 0.0) {
        FOR_EACH_NEAR_COLLIDER(k)
            if (!collider_near(k, a, a + delta, margin)) {
                continue;
            }
            float t = collider_sweep(k, a, delta, len, margin);
            if (t < first) {
                first = t;
                hit = int(k);
            }
        END_FOR_EACH_NEAR_COLLIDER
    }
    return first;
}

// Adds `value` fixed-point units to the 64-bit sum at word `w` (low word first): the low
// word's carry goes to the high word with the value's sign extension.
void add_fixed(uint w, float value) {
    int units = int(clamp(round(value), -2.0e9, 2.0e9));
    if (units == 0) {
        return;
    }
    uint low = uint(units);
    uint old = atomicAdd(body_pushes[w], low);
    uint high = (units < 0 ? 0xFFFFFFFFu : 0u) + (old + low < old ? 1u : 0u);
    if (high != 0u) {
        atomicAdd(body_pushes[w + 1u], high);
    }
}

// Gives collider k's body (if it has one) the impulse j at x, and its angular impulse about
// the body's centre of mass.
void push_body(uint k, VEC x, VEC j) {
    uint body = colliders[k].body;
    if (body == NO_BODY) {
        return;
    }
    float quantum = PUSH_QUANTUM_FRACTION * params.particle_mass * params.max_speed;
    float angular_quantum = quantum * params.smoothing_radius;
    VEC r = x - colliders[k].centre_of_mass.AXES;
#if DIM == 3
    vec3 l = cross(r, j);
#else
    vec3 l = vec3(0.0, 0.0, r.x * j.y - r.y * j.x);
#endif
    uint w = body * BODY_PUSH_CHANNELS * 2u;
    for (int axis = 0; axis < DIM; ++axis) {
        add_fixed(w + uint(axis) * 2u, j[axis] / quantum);
    }
    for (int axis = 0; axis < 3; ++axis) {
        add_fixed(w + uint(3 + axis) * 2u, l[axis] / angular_quantum);
    }
}

// Counts a contact of a particle moving at v with collider k's body (if it has one): the mean
// velocity of the fluid touching it limits how fast the fluid can push it.
void touch_body(uint k, VEC v) {
    uint body = colliders[k].body;
    if (body == NO_BODY) {
        return;
    }
    float quantum = PUSH_QUANTUM_FRACTION * params.max_speed;
    uint w = body * BODY_PUSH_CHANNELS * 2u;
    for (int axis = 0; axis < DIM; ++axis) {
        add_fixed(w + uint(6 + axis) * 2u, v[axis] / quantum);
    }
    add_fixed(w + 18u, 1.0);
}

// The fraction of the density kernel's weight inside a ball of `radius` whose surface is at
// distance d, and its derivative in d: the CPU's table, bilinearly interpolated (as its
// `ball_fraction`).
vec2 ball_fraction(float d, float radius) {
    float h = params.smoothing_radius;
    float at_u = h / (max(radius, 0.0) + h) * float(BALL_CURVATURES - 1);
    int j = min(int(at_u), BALL_CURVATURES - 2);
    float tu = at_u - float(j);
    float at = clamp(d / h, 0.0, 1.0) * float(WALL_SAMPLES - 1);
    int k = min(int(at), WALL_SAMPLES - 2);
    float td = at - float(k);
    int row = j * WALL_SAMPLES + k;
    float here = mix(ball_fraction_table[row], ball_fraction_table[row + WALL_SAMPLES], tu);
    float next = mix(ball_fraction_table[row + 1], ball_fraction_table[row + WALL_SAMPLES + 1], tu);
    return vec2(mix(here, next, td), (next - here) * float(WALL_SAMPLES - 1) / h);
}

// The kernel's share beyond a plane at signed distance a, and its derivative in a.
vec2 share_beyond(float a) {
    if (abs(a) >= params.smoothing_radius) {
        return vec2(a > 0.0 ? 0.0 : 1.0, 0.0);
    }
    vec2 wall = wall_fraction(abs(a));
    return a >= 0.0 ? wall : vec2(1.0 - wall.x, wall.y);
}

// What collider k adds to the density constraint of a particle at p, as fluid at rest filling
// it would: the share of a full neighbourhood it takes (0 beyond h), and in `gradient` that
// share's gradient in p. A ball takes its own table; a box the product over its axes of the
// kernel's share between its two faces (within 2% of the true share at a corner, where the
// plane through the nearest point counts two to three times too much); a distance grid that
// plane and its share correction; other shapes the plane. A particle inside counts as on the
// surface. As the CPU's `Collider::wall_term`.
float wall_term(uint k, VEC p, out VEC gradient) {
    gradient = VEC(0.0);
    float h = params.smoothing_radius;
    if (!collider_near(k, p, p, h)) {
        return 0.0;
    }
    ColliderBlock c = colliders[k];
    VEC q = rotate_by(c.rotation, p - c.centre.AXES, true);
    float distance = shape_distance(c, q);
    if (distance >= h) {
        return 0.0;
    }
#ifdef DISTANCE_GRIDS
    if (c.kind == SHAPE_GRID) {
        // The gradient by central differences of the whole share: the plane's kinks where two
        // surfaces are equally near, which its correction evens out only at the grid's points.
        float step = GRID_SHARE_STEP_FRACTION * h;
        VEC slopes;
        for (int axis = 0; axis < DIM; ++axis) {
            VEC e = VEC(0.0);
            e[axis] = step;
            float up = wall_fraction(max(grid_distance(c, q + e), 0.0)).x + grid_share_correction(c, q + e);
            float down = wall_fraction(max(grid_distance(c, q - e), 0.0)).x + grid_share_correction(c, q - e);
            slopes[axis] = (up - down) / (2.0 * step);
        }
        gradient = rotate_by(c.rotation, slopes, false);
        return clamp(wall_fraction(max(distance, 0.0)).x + grid_share_correction(c, q), 0.0, 1.0);
    }
#endif
    if (c.kind != SHAPE_BOX) {
        float d = max(distance, 0.0);
        vec2 wall = c.kind == SHAPE_BALL ? ball_fraction(d, c.extents.x) : wall_fraction(d);
        gradient = collider_normal(k, p) * wall.y;
        return wall.x;
    }
    VEC e = c.extents.AXES;
    if (distance < 0.0) {
        int nearest = 0;
        for (int axis = 1; axis < DIM; ++axis) {
            if (abs(q[axis]) - e[axis] > abs(q[nearest]) - e[nearest]) {
                nearest = axis;
            }
        }
        q[nearest] = q[nearest] < 0.0 ? -e[nearest] : e[nearest];
    }
    VEC shares;
    VEC slopes;
    for (int axis = 0; axis < DIM; ++axis) {
        vec2 low = share_beyond(-e[axis] - q[axis]);
        vec2 high = share_beyond(e[axis] - q[axis]);
        shares[axis] = low.x - high.x;
        slopes[axis] = high.y - low.y;
    }
    float share = 1.0;
    for (int axis = 0; axis < DIM; ++axis) {
        share *= shares[axis];
        for (int other = 0; other < DIM; ++other) {
            if (other != axis) {
                slopes[axis] *= shares[other];
            }
        }
    }
    gradient = rotate_by(c.rotation, slopes, false);
    return share;
}

// The passes below visit only the colliders find_near_colliders found, which the pass called
// with every point they may reach.

// Where a particle moving from a (outside every collider) towards b ends, in the tank: swept
// to its first contact, sliding from there by the rest of the move less its inward part (swept
// too), then pushed out of any shape it is still within. With `momentum` > 0 (the
// position-based solver's mass / dt) each displacement a collider took from the move is that
// much impulse on its body (a push-out only as far as the body's own approach).
VEC constrain_move(VEC a, VEC b, float momentum) {
    float margin = COLLIDER_MARGIN_FRACTION * params.smoothing_radius;
    VEC delta = clamp_to_bounds(b) - a;
    int hit;
    float t = first_contact(a, delta, margin, hit);
    VEC p = a + delta * t;
    if (hit >= 0) {
        VEC n = collider_normal(uint(hit), p);
        VEC rest = delta * (1.0 - t);
        VEC slide = clamp_to_bounds(p + rest - n * min(dot(rest, n), 0.0)) - p;
        int ignored;
        VEC end = p + slide * first_contact(p, slide, margin, ignored);
        if (momentum > 0.0) {
            push_body(uint(hit), end, (a + delta - end) * momentum);
        }
        p = end;
    }
    FOR_EACH_NEAR_COLLIDER(k)
        if (!collider_near(k, p, p, margin)) {
            continue;
        }
        float d = collider_distance(k, p) - margin;
        if (d < 0.0) {
            VEC n = collider_normal(k, p);
            VEC pushed = clamp_to_bounds(p - n * d);
            if (momentum > 0.0) {
                // The body gives the particle the momentum of its own approach, no more: a
                // particle caught against a wall or another body cannot keep pushing it away.
                float approach = min(max(dot(collider_velocity_at(k, p), n), 0.0) * params.time_step, -d);
                push_body(k, pushed, n * (-approach * momentum));
            }
            p = pushed;
        }
    END_FOR_EACH_NEAR_COLLIDER
    return p;
}

// The velocity of a particle at p after its contacts (within the skin or 1% of h beyond):
// relative to each surface, the inward part is reflected keeping collision_damping of it and
// the tangential part loses collision_friction; each change is the particle's impulse on the
// body, reversed, and each contact is counted with the velocity after it.
VEC respond(VEC p, VEC v) {
    float touch = 1.2 * COLLIDER_MARGIN_FRACTION * params.smoothing_radius;
    FOR_EACH_NEAR_COLLIDER(k)
        if (!collider_near(k, p, p, touch) || collider_distance(k, p) > touch) {
            continue;
        }
        VEC n = collider_normal(k, p);
        VEC surface = collider_velocity_at(k, p);
        VEC relative = v - surface;
        float inward = dot(relative, n);
        if (inward < 0.0) {
            VEC tangential = relative - n * inward;
            VEC after = surface + tangential * (1.0 - params.collision_friction)
                - n * (inward * params.collision_damping);
            push_body(k, p, (v - after) * params.particle_mass);
            v = after;
        }
        touch_body(k, v);
    END_FOR_EACH_NEAR_COLLIDER
    return v;
}

#endif
