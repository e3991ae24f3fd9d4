//! How many position-based iterations a frame records when the device decides the stop (a
//! `max_density_error`): every one up to `iterations` would cost a dispatch per pass even where
//! the step stopped long before, so the frame records a bound taken from the statistics of
//! recent frames, which arrive a few frames late.

/// Readbacks whose most iterations the bound covers (about half a second at 60 Hz).
const WINDOW: usize = 32;
/// The fewest iterations a frame records: water at rest that begins to move (a pool spawned a
/// little loose falls onto its floor) needs several at once, before the statistics can say so.
const MIN_BOUND: u32 = 4;
/// How much the bound grows after a frame that ran up to it.
const GROWTH: u32 = 4;

/// The bound on the iterations a frame records.
#[derive(Clone, Debug)]
pub(super) struct IterationBound {
    /// The most iterations a step ran, per recent readback (a ring).
    recent: [u32; WINDOW],
    next: usize,
    bound: u32,
}

impl Default for IterationBound {
    /// Before any statistics: every iteration.
    fn default() -> Self {
        IterationBound {
            recent: [0; WINDOW],
            next: 0,
            bound: u32::MAX,
        }
    }
}

impl IterationBound {
    /// Takes a readback's most iterations per step (`ran`): a frame that ran up to the bound
    /// may have needed more, so the bound grows fourfold; otherwise it is a quarter more than
    /// the most of the window, plus 1, and at least [`MIN_BOUND`]. A still pool needs the same each frame, so its bound never binds;
    /// a sudden need above it (a splash) is met within a few frames, compressing a little more
    /// meanwhile.
    pub(super) fn record(&mut self, ran: u32) {
        self.recent[self.next] = ran;
        self.next = (self.next + 1) % WINDOW;
        let most = self.recent.iter().copied().max().unwrap_or(0);
        self.bound = if ran >= self.bound {
            self.bound.saturating_mul(GROWTH)
        } else {
            most + most / 4 + 1
        };
    }

    /// The iterations to record, of at most `iterations`.
    pub(super) fn get(&self, iterations: u32) -> u32 {
        let iterations = iterations.max(1);
        self.bound.clamp(MIN_BOUND.min(iterations), iterations)
    }
}

#[cfg(test)]
mod tests {
    use super::IterationBound;

    /// The bound follows the most of recent frames with room to spare and grows fourfold
    /// while it binds.
    #[test]
    fn the_bound_follows_the_need() {
        let mut bound = IterationBound::default();
        assert_eq!(bound.get(100), 100);
        bound.record(10);
        assert_eq!(bound.get(100), 13);
        bound.record(13);
        assert_eq!(bound.get(100), 52);
        // One calm frame does not shrink it: the window still holds the 13.
        bound.record(0);
        assert_eq!(bound.get(100), 17);
        for _ in 0..32 {
            bound.record(0);
        }
        assert_eq!(bound.get(100), 4);
        assert_eq!(bound.get(3), 3);
    }
}
