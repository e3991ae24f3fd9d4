//! The classes generated from the parameter and class tables by `build/classes.rs`: the
//! resources `FluidParameters2D/3D` and `ParticleSpawner2D/3D` and the nodes
//! `FluidSimulation2D/3D` (their exports, setters, defaults and conversions), and
//! [`NodeScalars`]. Each class's own behaviour is in the file named for it.

use godot::classes::{Gradient, IResource, Material, Mesh, Node2D, Node3D, Resource, Shape2D, Shape3D};
use godot::prelude::*;
use sph_core::params::table::{FLUID_PARAMETERS, SPAWNER_PARAMETERS};
use sph_core::params::validate::check_number;
use sph_core::params::{WATER_SPACING_2D, WATER_SPACING_3D};
use sph_core::{BodySum, FluidParams, Issue, Space2, Space3, SpawnerParams};

use super::choices::{FluidSolver, NeighbourSearchMode};
use super::class_table::NODE_PROPERTIES;
use super::convert::{count_to_core, GodotVector};
use super::core::{self, Inputs, NodeClass, NodeCore, NodeSettings};
use super::fluid_simulation_2d::View2D;
use super::fluid_simulation_3d::View3D;
use super::scene_colliders::{Gathered, LevelScale};
use super::spawner::{regions, spawn_data, spawn_dictionary, SpawnerValues};
use crate::render::RenderMode;

include!(concat!(env!("OUT_DIR"), "/classes.rs"));
