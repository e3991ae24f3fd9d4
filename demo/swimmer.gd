# The demo's swimmer: a character body that walks the tank's floor (A and D, or back and forth on
# its own), and in the water floats up and drifts with the current through its FluidBuoyancy2D
# child, which adds the water's buoyancy and drag to its velocity each physics tick.
extends "res://demo/body_outline.gd"

## Walking speed on the floor (px/s).
const WALK_SPEED := 120.0
## How much of its walking a swimmer keeps in the water.
const SWIM_SHARE := 0.3

var _direction := 1.0

@onready var _buoyancy: FluidBuoyancy2D = $Buoyancy


func _physics_process(delta: float) -> void:
	var body := self as Node as CharacterBody2D
	body.velocity += body.get_gravity() * delta
	var steer := Input.get_axis("ui_left", "ui_right")
	if steer != 0.0:
		_direction = signf(steer)
	elif body.is_on_wall():
		_direction = -_direction
	var walk := WALK_SPEED * _direction * (SWIM_SHARE if _buoyancy.is_in_fluid() else 1.0)
	if body.is_on_floor() or _buoyancy.is_in_fluid():
		# Walking sets the speed along the floor; in the water the current keeps its share.
		body.velocity.x = lerpf(body.velocity.x, walk, 0.2)
	body.move_and_slide()
