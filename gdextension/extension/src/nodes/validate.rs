//! Rejects or clamps out-of-range parameters with a message naming the parameter. The ranges are
//! the ones exported to the inspector (`#[export(range = ...)]`), read back from Godot's class
//! database, so the inspector and the validation cannot disagree.

use std::collections::HashMap;
use std::rc::Rc;

use godot::classes::ClassDb;
use godot::prelude::*;
use godot::register::info::PropertyHint;

#[derive(Clone, Copy, Debug)]
struct Range {
    min: f64,
    max: f64,
    or_greater: bool,
    or_less: bool,
}

/// Range-checks the numeric properties of one class.
pub struct Validator {
    class: &'static str,
    ranges: Rc<HashMap<String, Range>>,
    /// What was clamped or replaced, one message per parameter.
    pub messages: Vec<String>,
}

thread_local! {
    /// Exported ranges by class: fixed once the classes are registered, and the node validates
    /// every physics frame, so they are read from the class database once.
    static RANGES: std::cell::RefCell<HashMap<&'static str, Rc<HashMap<String, Range>>>> = Default::default();
}

impl Validator {
    /// A validator with the exported ranges of `class`.
    pub fn new(class: &'static str) -> Self {
        let ranges = RANGES.with(|cache| {
            cache
                .borrow_mut()
                .entry(class)
                .or_insert_with(|| Rc::new(read_ranges(class)))
                .clone()
        });
        Validator {
            class,
            ranges,
            messages: Vec::new(),
        }
    }

    /// `value` if finite and in range; otherwise the nearest bound (or `fallback` for NaN/Inf),
    /// with a message.
    pub fn check(&mut self, name: &str, value: f64, fallback: f64) -> f64 {
        if !value.is_finite() {
            self.messages.push(format!(
                "{}.{name} = {value} is not a finite number: using {fallback}",
                self.class
            ));
            return fallback;
        }
        let Some(r) = self.ranges.get(name).copied() else {
            return value;
        };
        let clamped = if value < r.min && !r.or_less {
            r.min
        } else if value > r.max && !r.or_greater {
            r.max
        } else {
            value
        };
        if clamped != value {
            self.messages.push(format!(
                "{}.{name} = {value} is outside its range [{}, {}]: clamped to {clamped}",
                self.class, r.min, r.max
            ));
        }
        clamped
    }

    /// A vector whose components must be finite.
    pub fn check_vector<V: FiniteVector>(&mut self, name: &str, value: V, fallback: V) -> V {
        if value.all_finite() {
            return value;
        }
        self.messages.push(format!(
            "{}.{name} = {value} is not finite: using {fallback}",
            self.class
        ));
        fallback
    }
}

/// A Godot vector whose components can be checked for NaN and infinities.
pub trait FiniteVector: Copy + std::fmt::Display {
    /// True when no component is NaN or infinite.
    fn all_finite(&self) -> bool;
}

impl FiniteVector for Vector2 {
    fn all_finite(&self) -> bool {
        self.x.is_finite() && self.y.is_finite()
    }
}

impl FiniteVector for Vector3 {
    fn all_finite(&self) -> bool {
        self.x.is_finite() && self.y.is_finite() && self.z.is_finite()
    }
}

/// The `#[export(range = ...)]` ranges of `class`, by property name.
fn read_ranges(class: &str) -> HashMap<String, Range> {
    let mut ranges = HashMap::new();
    for prop in ClassDb::singleton().class_get_property_list(class).iter_shared() {
        let hint = prop.get("hint").map(|v| v.to::<i64>()).unwrap_or(0);
        if hint != PropertyHint::RANGE.ord() as i64 {
            continue;
        }
        let name = prop.get("name").map(|v| v.to_string()).unwrap_or_default();
        let hint_string = prop.get("hint_string").map(|v| v.to_string()).unwrap_or_default();
        let parts: Vec<&str> = hint_string.split(',').map(str::trim).collect();
        let (Some(min), Some(max)) = (
            parts.first().and_then(|s| s.parse().ok()),
            parts.get(1).and_then(|s| s.parse().ok()),
        ) else {
            continue;
        };
        ranges.insert(
            name,
            Range {
                min,
                max,
                or_greater: parts.contains(&"or_greater"),
                or_less: parts.contains(&"or_less"),
            },
        );
    }
    ranges
}
