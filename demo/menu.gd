# The demo menu (`make demo` with a display): opens the 2D or the 3D dam break, the tile cave or
# the height-map terrain.
extends Control


func _ready() -> void:
	$Box/DamBreak2D.pressed.connect(
		get_tree().change_scene_to_file.bind("res://demo/dam_break_2d.tscn")
	)
	$Box/DamBreak3D.pressed.connect(
		get_tree().change_scene_to_file.bind("res://demo/dam_break_3d.tscn")
	)
	$Box/Cave2D.pressed.connect(get_tree().change_scene_to_file.bind("res://demo/cave_2d.tscn"))
	$Box/Terrain3D.pressed.connect(
		get_tree().change_scene_to_file.bind("res://demo/terrain_3d.tscn")
	)
