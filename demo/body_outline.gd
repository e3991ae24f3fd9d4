# Draws a physics body's circle and rectangle shapes, filled: the demo's obstacles, crate and
# swimmer need a look of their own (the fluid needs nothing from them but their collision shapes).
extends PhysicsBody2D

@export var colour := Color(0.55, 0.45, 0.35)


func _draw() -> void:
	for child in get_children():
		if not child is CollisionShape2D:
			continue
		var shape: Shape2D = (child as CollisionShape2D).shape
		draw_set_transform_matrix((child as Node2D).transform)
		if shape is CircleShape2D:
			draw_circle(Vector2.ZERO, (shape as CircleShape2D).radius, colour)
		elif shape is RectangleShape2D:
			var size := (shape as RectangleShape2D).size
			draw_rect(Rect2(-size * 0.5, size), colour)
