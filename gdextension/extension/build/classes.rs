//! The user-facing classes, generated from the parameter table (`sph_core::params::table`) and
//! the class table (`src/nodes/class_table.rs`): each resource's and node's exported fields with
//! their tooltips (doc, unit, range), setters that report a change, defaults, and typed
//! conversions to and from `sph_core`. The generated code names every field, so a parameter
//! renamed on one side only fails to compile.

use std::fmt::Write;

#[path = "../../core/src/params/table.rs"]
#[allow(dead_code)]
mod table;

#[path = "../src/nodes/class_table.rs"]
#[allow(dead_code)]
mod class_table;

use class_table::{Property, CLASS_DOCS, NODE_PROPERTIES, PARAMETERS_PRESET, SPAWNER_REGIONS, WATCHED};
#[allow(unused_imports)]
use table::{exponential, linear, Declaration, Kind, FLUID_PARAMETERS, NONE, SPAWNER_PARAMETERS};

/// One of the two dimensions, as the generated code names it.
struct Dim {
    n: usize,
    /// `2D` or `3D`.
    tag: &'static str,
    space: &'static str,
    vector: &'static str,
    base: &'static str,
    length: &'static str,
}

const DIMS: [Dim; 2] = [
    Dim {
        n: 2,
        tag: "2D",
        space: "Space2",
        vector: "Vector2",
        base: "Node2D",
        length: "px",
    },
    Dim {
        n: 3,
        tag: "3D",
        space: "Space3",
        vector: "Vector3",
        base: "Node3D",
        length: "m",
    },
];

impl Dim {
    fn index(&self) -> usize {
        self.n - 2
    }
}

/// `x` as a tooltip shows it: `200`, `0.01`, `1e11`, `1e-5`.
fn number(x: f64) -> String {
    let a = x.abs();
    if a != 0.0 && !(1e-3..1e5).contains(&a) {
        format!("{x:e}")
    } else {
        format!("{x}")
    }
}

/// The tooltip of `d` in `dim`: its doc, what `note` adds, and its range and unit.
fn tooltip(d: &Declaration, dim: &Dim, note: &str) -> String {
    let mut text = format!("{}{note}", d.doc).replace("{D}", dim.tag);
    let r = d.range(dim.n);
    let (min, max) = (number(r.min), number(r.max));
    match d.kind {
        Kind::Count => write!(text, " Range: {min} to {max}."),
        Kind::Number if r.unit.is_empty() => write!(text, " Range: {min} to {max} (dimensionless)."),
        Kind::Number => write!(text, " Range: {min} to {max} {}.", r.unit),
        _ if !r.unit.is_empty() => write!(text, " Unit: {}.", r.unit),
        _ => Ok(()),
    }
    .unwrap();
    text
}

/// The attributes and declaration of an exported field with a setter.
fn field(out: &mut String, d: &Declaration, dim: &Dim, ty: &str, hint: &str, note: &str) {
    writeln!(out, "    #[doc = {:?}]", tooltip(d, dim, note)).unwrap();
    if !d.group.is_empty() {
        writeln!(out, "    #[export_group(name = {:?})]", d.group).unwrap();
    }
    let r = d.range(dim.n);
    if !hint.is_empty() {
        writeln!(out, "    #[export({hint})]").unwrap();
    } else if matches!(d.kind, Kind::Number | Kind::Count) {
        let mut args = format!("{:?}, {:?}, {:?}", r.min, r.max, r.step);
        if r.exp {
            args.push_str(", exp");
        }
        if !r.unit.is_empty() && r.unit.chars().count() <= 8 {
            write!(args, ", suffix = {:?}", r.unit).unwrap();
        }
        writeln!(out, "    #[export(range = ({args}))]").unwrap();
    } else {
        writeln!(out, "    #[export]").unwrap();
    }
    writeln!(out, "    #[var(set)]\n    pub(crate) {}: {ty},", d.name).unwrap();
}

/// A `#[func]` setter that stores the value and runs `notify`.
fn setter(out: &mut String, name: &str, ty: &str, notify: &str) {
    writeln!(
        out,
        "    /// Sets `{name}`.\n    #[func]\n    fn set_{name}(&mut self, value: {ty}) {{\n        \
         self.{name} = value;\n        {notify}\n    }}"
    )
    .unwrap();
}

/// The Godot type of a parameter of `kind` in `dim`.
fn parameter_type(d: &Declaration, dim: &Dim) -> String {
    match d.kind {
        Kind::Number => "f64".into(),
        Kind::Count => "i32".into(),
        Kind::Flag => "bool".into(),
        Kind::Vector => dim.vector.into(),
        Kind::Choice if d.name == "solver" => "FluidSolver".into(),
        Kind::Integer => "i64".into(),
        _ => panic!("parameter {} has no Godot type", d.name),
    }
}

/// The core's value of parameter `d` (entry `i` of `table`) from the resource's field.
fn to_core(d: &Declaration, table: &str, i: usize, dim: &Dim) -> String {
    let f = d.name;
    match d.kind {
        // A count the core cannot hold (a negative one) is checked here, where its value is known.
        Kind::Count => format!("{f}: count_to_core(self.{f}, &{table}[{i}], {}, &mut issues)", dim.n),
        Kind::Vector => format!("{f}: GodotVector::to_core(self.{f})"),
        Kind::Choice => format!("{f}: self.{f}.into()"),
        _ => format!("{f}: self.{f}"),
    }
}

/// The resource's field from the core's value of parameter `d`.
fn from_core(d: &Declaration, dim: &Dim) -> String {
    let f = d.name;
    match d.kind {
        Kind::Count => format!("{f}: p.{f}.min(i32::MAX as u32) as i32"),
        Kind::Vector => format!("{f}: {}::from_core(p.{f})", dim.vector),
        Kind::Choice => format!("{f}: p.{f}.into()"),
        _ => format!("{f}: p.{f}"),
    }
}

fn class_doc(class: &str, dim: &Dim) -> String {
    let doc = CLASS_DOCS
        .iter()
        .find(|(name, _)| *name == class)
        .unwrap_or_else(|| panic!("no doc for {class}"))
        .1;
    format!("#[doc = {:?}]", doc.replace("{D}", dim.tag))
}

/// A resource class over `table`, converting to and from the core's `core` struct; the
/// spawner also has its regions.
fn resource(out: &mut String, prefix: &str, core: &str, table: &[Declaration], dim: &Dim) {
    let class = format!("{prefix}{}", dim.tag);
    let regions = (prefix == "ParticleSpawner").then_some(&SPAWNER_REGIONS);
    let i = dim.index();
    writeln!(
        out,
        "{}\n#[derive(GodotClass)]\n#[class(tool, base = Resource)]\npub struct {class} {{",
        class_doc(prefix, dim)
    )
    .unwrap();
    let preset = (prefix == "FluidParameters").then_some(&PARAMETERS_PRESET);
    for extra in regions.iter().chain(&preset) {
        field(out, &extra.decl, dim, extra.types[i], "", extra.notes[i]);
    }
    for d in table {
        field(out, d, dim, &parameter_type(d, dim), "", "");
    }
    writeln!(out, "    base: Base<Resource>,\n}}\n").unwrap();

    let (extra_param, extra_arg, extra_field) = match (regions, preset) {
        (Some(r), _) => (
            format!(", regions: {}", r.types[i]),
            format!(", {}", r.defaults[i]),
            "regions, ".to_owned(),
        ),
        (None, Some(p)) => (
            String::new(),
            String::new(),
            format!("{}: {}, ", p.decl.name, p.defaults[i]),
        ),
        (None, None) => (String::new(), String::new(), String::new()),
    };
    let core = format!("{core}::<{}>", dim.space);
    writeln!(
        out,
        "#[godot_api]\nimpl IResource for {class} {{\n    fn init(base: Base<Resource>) -> Self {{\n        \
         Self::from_core(base, &{core}::default(){extra_arg})\n    }}\n}}\n\n#[godot_api]\nimpl {class} {{"
    )
    .unwrap();
    let notify = "self.base_mut().emit_changed();";
    for extra in regions.iter().chain(&preset) {
        setter(out, extra.decl.name, extra.types[i], notify);
    }
    for d in table {
        setter(out, d.name, &parameter_type(d, dim), notify);
    }
    let from: Vec<String> = table.iter().map(|d| from_core(d, dim)).collect();
    let table_name = if regions.is_some() {
        "SPAWNER_PARAMETERS"
    } else {
        "FLUID_PARAMETERS"
    };
    let to: Vec<String> = table
        .iter()
        .enumerate()
        .map(|(i, d)| to_core(d, table_name, i, dim))
        .collect();
    writeln!(
        out,
        "}}\n\nimpl {class} {{
    /// A new resource holding `p`.
    pub fn from_params(p: &{core}{extra_param}) -> Gd<Self> {{
        Gd::from_init_fn(|base| Self::from_core(base, p{}))
    }}

    fn from_core(base: Base<Resource>, p: &{core}{extra_param}) -> Self {{
        Self {{ {extra_field}{}, base }}
    }}

    /// The values as the core takes them, not yet validated but for the counts (which the
    /// core's type cannot hold when negative), with what was wrong with those.
    pub fn to_core(&self) -> ({core}, Vec<Issue>) {{
        let mut issues = Vec::new();
        let values = {core} {{ {}{} }};
        (values, issues)
    }}
}}
{}",
        if regions.is_some() { ", regions" } else { "" },
        from.join(", "),
        to.join(", "),
        // The physical parameters leave the tank and the pointer to the node.
        if regions.is_some() {
            String::new()
        } else {
            format!(", ..{core}::default()")
        },
        if regions.is_some() {
            spawner_reads(dim)
        } else {
            String::new()
        },
    )
    .unwrap();
}

/// The spawner's reads: its settings for the node and its spawn data for scripts.
fn spawner_reads(dim: &Dim) -> String {
    let (class, space, vector) = (format!("ParticleSpawner{}", dim.tag), dim.space, dim.vector);
    let spacing = if dim.n == 2 {
        "WATER_SPACING_2D"
    } else {
        "WATER_SPACING_3D"
    };
    format!(
        "
impl {class} {{
    /// The settings and regions as the core takes them.
    pub fn spawn_settings(&self) -> SpawnerValues<{space}> {{
        let (settings, issues) = self.to_core();
        SpawnerValues {{ settings, issues, regions: regions(&self.regions) }}
    }}
}}

#[godot_api(secondary)]
impl {class} {{
    /// The spawn data: `{{ \"positions\": Packed{vector}Array, \"velocities\": Packed{vector}Array }}`.
    /// With spacing and particle_count both 0 it spawns at the presets' particle spacing (a node
    /// uses its parameters' particle_spacing). A spawner that asks for more than 4194304
    /// particles (a tiny spacing over a large region) gets an error and empty arrays, at once.
    #[func]
    fn get_spawn_data(&self) -> VarDictionary {{
        let data = spawn_data(self.spawn_settings(), {spacing}, {class:?});
        spawn_dictionary::<_, {vector}, Packed{vector}Array>(&data)
    }}
}}
"
    )
}

/// The node properties of plain data, of one type in every dimension that has them: the ones in
/// `NodeScalars`, with their index in the table.
fn scalars() -> impl Iterator<Item = (usize, &'static Property)> {
    const PLAIN: &[&str] = &["f64", "i32", "u32", "bool", "NeighbourSearchMode", "RenderMode"];
    NODE_PROPERTIES.iter().enumerate().filter(|(_, p)| {
        let ty = scalar_type(p);
        PLAIN.contains(&ty) && p.types.iter().all(|t| t.is_empty() || *t == ty)
    })
}

/// The type of a property in the dimensions that have it.
fn scalar_type(p: &Property) -> &'static str {
    p.types.into_iter().find(|t| !t.is_empty()).unwrap_or_default()
}

/// A property's default in `dim`; a dimension without the property holds its type's default,
/// which nothing reads.
fn scalar_default(p: &Property, dim: &Dim) -> &'static str {
    match p.defaults[dim.index()] {
        "" => "Default::default()",
        value => value,
    }
}

/// `NodeScalars`: the plain values of a node's properties, their defaults per dimension and
/// their validation.
fn node_scalars(out: &mut String) {
    writeln!(
        out,
        "/// The plain values of a fluid node's properties (a property one dimension lacks holds its\n\
         /// type's default there).\n#[derive(Clone, Copy, Debug, PartialEq)]\npub struct NodeScalars {{"
    )
    .unwrap();
    for (_, p) in scalars() {
        writeln!(
            out,
            "    /// See the node's `{}`.\n    pub {}: {},",
            p.decl.name,
            p.decl.name,
            scalar_type(p)
        )
        .unwrap();
    }
    writeln!(out, "}}\n\nimpl NodeScalars {{\n    /// A new node's values in `dim` dimensions.\n    pub fn defaults(dim: usize) -> Self {{").unwrap();
    for dim in &DIMS {
        let values: Vec<String> = scalars()
            .map(|(_, p)| format!("{}: {}", p.decl.name, scalar_default(p, dim)))
            .collect();
        writeln!(
            out,
            "        if dim == {} {{\n            return Self {{ {} }};\n        }}",
            dim.n,
            values.join(", ")
        )
        .unwrap();
    }
    writeln!(
        out,
        "        unreachable!(\"a fluid has 2 or 3 dimensions\")\n    }}\n\n    \
         /// These values in their ranges in `dim` dimensions (non-finite ones take the defaults), and\n    \
         /// what was changed.\n    pub fn validated(mut self, dim: usize) -> (Self, Vec<Issue>) {{\n        \
         let (fallback, mut issues) = (Self::defaults(dim), Vec::new());"
    )
    .unwrap();
    for (i, p) in scalars() {
        let f = p.decl.name;
        let decl = format!("&NODE_PROPERTIES[{i}].decl");
        let check = match p.decl.kind {
            Kind::Number => format!("check_number(&mut self.{f}, fallback.{f}, {decl}, dim, &mut issues);"),
            Kind::Count => format!(
                "let mut {f} = self.{f} as f64;\n        \
                 check_number(&mut {f}, fallback.{f} as f64, {decl}, dim, &mut issues);\n        \
                 self.{f} = {f} as {};",
                scalar_type(p)
            ),
            _ => continue,
        };
        // Only where the node has the property: elsewhere its range is empty.
        let lacking: Vec<String> = DIMS
            .iter()
            .filter(|dim| p.types[dim.index()].is_empty())
            .map(|dim| format!("dim != {}", dim.n))
            .collect();
        if lacking.is_empty() {
            writeln!(out, "        {check}").unwrap();
        } else {
            writeln!(
                out,
                "        if {} {{\n            {check}\n        }}",
                lacking.join(" && ")
            )
            .unwrap();
        }
    }
    writeln!(out, "        (self, issues)\n    }}\n}}\n").unwrap();
}

/// A fluid node class: its exports, setters, defaults, scalars and vector reads.
fn node(out: &mut String, dim: &Dim) {
    let class = format!("FluidSimulation{}", dim.tag);
    let i = dim.index();
    let present = || NODE_PROPERTIES.iter().filter(move |p| !p.types[i].is_empty());
    writeln!(
        out,
        "{}\n#[derive(GodotClass)]\n#[class(tool, init, base = {})]\npub struct {class} {{",
        class_doc(&class, dim),
        dim.base
    )
    .unwrap();
    for p in present() {
        writeln!(out, "    #[init(val = {})]", p.defaults[i]).unwrap();
        field(out, &p.decl, dim, p.types[i], p.hints[i], p.notes[i]);
    }
    writeln!(
        out,
        "    #[init(val = NodeCore::new({class:?}))]\n    pub(crate) core: NodeCore<{}>,\n    \
         pub(crate) view: View{},\n    base: Base<{}>,\n}}\n",
        dim.space, dim.tag, dim.base
    )
    .unwrap();
    let mut scalar_fields: Vec<String> = scalars()
        .filter(|(_, p)| !p.types[i].is_empty())
        .map(|(_, p)| format!("{0}: self.{0}", p.decl.name))
        .collect();
    if scalars().any(|(_, p)| p.types[i].is_empty()) {
        scalar_fields.push(format!("..NodeScalars::defaults({})", dim.n));
    }
    writeln!(
        out,
        "impl {class} {{
    /// The plain values of the properties, not yet validated.
    pub(crate) fn scalars(&self) -> NodeScalars {{
        NodeScalars {{ {} }}
    }}
}}

impl NodeClass for {class} {{
    type Space = {space};

    fn core(&self) -> &NodeCore<{space}> {{
        &self.core
    }}

    fn core_mut(&mut self) -> &mut NodeCore<{space}> {{
        &mut self.core
    }}

    fn name(&self) -> StringName {{
        self.base().get_name()
    }}

    fn resources(&self) -> Vec<Gd<Resource>> {{
        [{watched}].into_iter().flatten().collect()
    }}

    fn inputs(&self) -> Inputs<{space}> {{
        let spawner = self.spawner.clone().unwrap_or_else(ParticleSpawner{tag}::new_gd);
        let spawner = spawner.bind().spawn_settings();
        Inputs {{
            params: self.parameters.as_ref().map(|p| {{
                let p = p.bind();
                let (values, issues) = p.to_core();
                (values, issues, p.preset_name.to_string())
            }}),
            spawner,
            bounds: (self.bounds.position.to_core(), self.bounds.size.to_core()),
            interaction_point: self.interaction_point.to_core(),
            scalars: self.scalars(),
            gradient: self.gradient.clone(),
        }}
    }}

    fn gather_colliders(&mut self, s: &NodeSettings<{space}>) -> Gathered<{space}> {{
        let fluid = self.to_gd().upcast::<{base}>();
        let (mask, coupling) = (s.scalars.collision_mask, s.scalars.two_way_coupling);
        let level = LevelScale::new(&s.sim.params, s.scalars.level_cell);
        self.view.colliders.gather(&fluid, mask, coupling, s.push_scale, &level)
    }}

    fn apply_pushes(&mut self, pushes: Vec<BodySum<{space}>>) {{
        let fluid = self.to_gd().upcast::<{base}>();
        self.view.colliders.apply_pushes(&fluid, pushes);
    }}
}}

#[godot_api]
impl {class} {{",
        scalar_fields.join(", "),
        space = dim.space,
        tag = dim.tag,
        base = dim.base,
        watched = WATCHED
            .iter()
            .map(|name| format!("self.{name}.clone().map(Gd::upcast)"))
            .collect::<Vec<_>>()
            .join(", "),
    )
    .unwrap();
    for p in present() {
        setter(out, p.decl.name, p.types[i], "self.core.touch();");
    }
    for (what, unit, read) in [
        ("Positions", format!("{}, local", dim.length), "positions"),
        ("Velocities", format!("{}/s", dim.length), "velocities"),
    ] {
        writeln!(
            out,
            "    /// {what} ({unit}) in id order (get_particle_ids()). Reads the GPU back: call it when needed, not every frame.
    #[func]
    fn get_{read}(&self) -> Packed{vector}Array {{
        self.core.read(|b| b.{read}()).into_iter().map({vector}::from_core).collect()
    }}",
            vector = dim.vector
        )
        .unwrap();
    }
    writeln!(
        out,
        "    /// Adds particles at `positions` ({length}, local) with `velocities` ({length}/s, as many), before the
    /// next frame's steps; those the budget (`max_particles`) has no room for are dropped and counted
    /// (get_particle_counts()), and so, unless `allow_overlap`, is each one closer than 0.9
    /// `particle_spacing` to the water (as of the last step) or to an earlier one of the call. Bad input
    /// (lengths that differ, a value not finite, a position outside the bounds) is refused with an error,
    /// and nothing is added.
    #[func]
    fn add_particles(
        &mut self,
        positions: Packed{vector}Array,
        velocities: Packed{vector}Array,
        #[opt(default = false)] allow_overlap: bool,
    ) {{
        let convert = |a: &Packed{vector}Array| a.as_slice().iter().map(|&v| v.to_core()).collect::<Vec<_>>();
        core::add_particles(self, convert(&positions), convert(&velocities), allow_overlap);
    }}
    /// Removes every particle inside `shape` placed by `transform` (the node's local frame) before the
    /// next frame's steps. On the GPU: circles, rectangles, capsules (and spheres, boxes, cylinders).
    #[func]
    fn remove_particles_in(&mut self, shape: Option<Gd<Shape{tag}>>, transform: Transform{tag}) {{
        let placed = match shape {{
            Some(shape) => crate::nodes::scene_colliders::placed_shape_{lower}(shape, transform),
            None => Err(\"shape is null\".to_owned()),
        }};
        core::remove_particles_in(self, placed);
    }}
    /// The live particles' ids, ascending: the order of get_positions(). An id stays with its particle
    /// while others come and go. Reads the GPU back.
    #[func]
    fn get_particle_ids(&self) -> PackedInt64Array {{
        self.core.read(|b| b.ids()).into_iter().map(i64::from).collect()
    }}",
        length = dim.length,
        vector = dim.vector,
        tag = dim.tag,
        lower = dim.tag.to_lowercase(),
    )
    .unwrap();
    writeln!(out, "}}\n").unwrap();
}

/// The source of every generated class.
pub fn generate() -> String {
    let mut out = String::from("// Generated by build/classes.rs from the parameter and class tables.\n\n");
    for dim in &DIMS {
        resource(&mut out, "FluidParameters", "FluidParams", FLUID_PARAMETERS, dim);
        resource(&mut out, "ParticleSpawner", "SpawnerParams", SPAWNER_PARAMETERS, dim);
        node(&mut out, dim);
    }
    node_scalars(&mut out);
    out
}
