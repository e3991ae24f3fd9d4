//! Particles that leave at a set time (spray, rain): the ids of each batch given a lifetime, with
//! the simulated time at which it leaves. A batch's ids are consecutive (both backends give an
//! appended batch the next ids in order), so the table holds ranges, not a value per particle,
//! and the backends need no per-particle storage for it: a frame removes the ranges that are due
//! before its steps, as it removes the particles in a drain.

use std::ops::Range;

/// Id ranges and the simulated time (s) at which each leaves, in the order they were given.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Lifetimes {
    ranges: Vec<(Range<u32>, f64)>,
}

impl Lifetimes {
    /// Particles `ids` leave at simulated time `at` (a batch that follows the last one and
    /// leaves at the same time joins it).
    pub fn add(&mut self, ids: Range<u32>, at: f64) {
        if ids.is_empty() {
            return;
        }
        if let Some((last, when)) = self.ranges.last_mut() {
            if last.end == ids.start && *when == at {
                last.end = ids.end;
                return;
            }
        }
        self.ranges.push((ids, at));
    }

    /// Takes the ranges due at `now` (those whose time is not after it).
    pub fn take_due(&mut self, now: f64) -> Vec<Range<u32>> {
        let mut due = Vec::new();
        self.ranges.retain(|(ids, at)| {
            let leaving = *at <= now;
            if leaving {
                due.push(ids.clone());
            }
            !leaving
        });
        due
    }

    /// The simulated time at which each of `ids` leaves, 0 for those with no lifetime.
    pub fn leave_times(&self, ids: &[u32]) -> Vec<f64> {
        ids.iter()
            .map(|id| self.ranges.iter().find(|(r, _)| r.contains(id)).map_or(0.0, |r| r.1))
            .collect()
    }

    /// The table of particles `ids` (ascending) that leave at `times` (0: no lifetime), or why
    /// it cannot be (lengths differ, a time that is not finite or is below 0).
    pub fn from_leave_times(ids: &[u32], times: &[f64]) -> Result<Self, String> {
        if times.len() != ids.len() {
            return Err(format!(
                "{} leave times for {} ids: one per particle (0 for none)",
                times.len(),
                ids.len()
            ));
        }
        let mut table = Lifetimes::default();
        for (i, (&id, &at)) in ids.iter().zip(times).enumerate() {
            if !(at.is_finite() && at >= 0.0) {
                return Err(format!("leave_times[{i}] = {at} is not a time >= 0"));
            }
            if at > 0.0 {
                table.add(id..id + 1, at);
            }
        }
        Ok(table)
    }

    /// Whether no particle has a lifetime.
    pub fn is_empty(&self) -> bool {
        self.ranges.is_empty()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn batches_leave_when_due_and_the_rest_stay() {
        let mut table = Lifetimes::default();
        table.add(0..10, 1.0);
        table.add(10..15, 1.0);
        table.add(20..25, 0.5);
        table.add(25..25, 0.1);
        assert_eq!(table.ranges.len(), 2, "a following batch with the same time joins");
        assert_eq!(table.take_due(0.4), Vec::<Range<u32>>::new());
        assert_eq!(table.take_due(0.5), vec![20..25]);
        assert_eq!(table.leave_times(&[3, 14, 16]), vec![1.0, 1.0, 0.0]);
        assert_eq!(table.take_due(2.0), vec![0..15]);
        assert!(table.is_empty());
    }

    #[test]
    fn a_saved_table_comes_back_from_its_leave_times() {
        let mut table = Lifetimes::default();
        table.add(4..8, 3.0);
        let ids = [1, 4, 5, 6, 7];
        let times = table.leave_times(&ids);
        assert_eq!(times, vec![0.0, 3.0, 3.0, 3.0, 3.0]);
        assert_eq!(Lifetimes::from_leave_times(&ids, &times), Ok(table));
        let error = Lifetimes::from_leave_times(&ids, &[0.0, -1.0, 0.0, 0.0, 0.0]).unwrap_err();
        assert!(error.contains("leave_times[1] = -1"), "{error}");
        assert!(Lifetimes::from_leave_times(&ids, &[0.0])
            .unwrap_err()
            .contains("1 leave times for 5 ids"));
    }
}
