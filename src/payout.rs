//! The winch: payout and reel-in limits, and the re-meshing rule for the variable first link.
//!
//! The first link carries the payout (l'_1 = winch rate). It is kept in the band
//! [`MERGE_BELOW`, `SPLIT_ABOVE`] times the nominal segment length: above the band it is split
//! (a new node at [`SPLIT_ABOVE`] - 1 nominal lengths from the attachment, the rest a nominal
//! link), below it merged with the link under it. The gap between the band edges and the link
//! lengths an event leaves (0.6 after a split, 1.5 after a merge) is the hysteresis that keeps
//! a rate reversal from re-meshing back at once. So the generalized mass S_1 l_1^2 never
//! vanishes and the top link never becomes the stiffest in the chain, except when one link is
//! left and the tether is reeled in to its minimum length.

/// Split the first link when it grows past this multiple of the nominal segment length.
pub const SPLIT_ABOVE: f64 = 1.6;
/// Merge the first link into the second when it shrinks below this multiple.
pub const MERGE_BELOW: f64 = 0.5;

/// What the winch does next inside a step.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Event {
    /// Link 1 reaches the split length.
    Split,
    /// Link 1 reaches the merge length.
    Merge,
    /// The deployed length reaches winch.min_length or winch.max_length (m).
    Limit(f64),
}

/// Winch limits and their episode flags.
#[derive(Clone, Debug, PartialEq)]
pub struct Winch {
    /// Nominal segment length, m (the initial length over the initial segment count).
    pub nominal: f64,
    /// Smallest deployed length, m: reel-in stops there.
    pub min_length: f64,
    /// Largest deployed length, m: payout stops there.
    pub max_length: f64,
    /// True while the winch is held at a limit (so the warning is given once per episode).
    pub at_limit: bool,
    /// True while some link tension is negative (one warning per episode).
    pub slack: bool,
    /// Splits and merges so far.
    pub remesh_events: u64,
    /// Largest relative jump in top tension across a split or merge so far.
    pub remesh_jump: f64,
    /// Warnings raised since the caller last took them (limits, slack episodes).
    pub notices: Vec<String>,
}

impl Winch {
    /// The payout speed the tether actually gets, m/s: the requested `rate`, or 0 where it
    /// would take the deployed `length` (m) past a limit.
    pub fn effective_rate(&self, rate: f64, length: f64) -> f64 {
        let tiny = 1e-12 * self.max_length;
        if (rate < 0.0 && length <= self.min_length + tiny)
            || (rate > 0.0 && length >= self.max_length - tiny)
        {
            0.0
        } else {
            rate
        }
    }

    /// The next event for first-link length `l1` (m), deployed length `length` (m), `links`
    /// links and payout speed `rate` (m/s): the time to it (s) and what it is.
    pub fn next_event(
        &self,
        l1: f64,
        length: f64,
        links: usize,
        rate: f64,
    ) -> Option<(f64, Event)> {
        if rate > 0.0 {
            let split = (SPLIT_ABOVE * self.nominal - l1) / rate;
            let limit = (self.max_length - length) / rate;
            Some(if split < limit {
                (split, Event::Split)
            } else {
                (limit, Event::Limit(self.max_length))
            })
        } else if rate < 0.0 {
            let limit = (self.min_length - length) / rate;
            let merge = if links >= 2 {
                (MERGE_BELOW * self.nominal - l1) / rate
            } else {
                f64::INFINITY
            };
            Some(if merge < limit {
                (merge, Event::Merge)
            } else {
                (limit, Event::Limit(self.min_length))
            })
        } else {
            None
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn winch() -> Winch {
        Winch {
            nominal: 5.0,
            min_length: 1.0,
            max_length: 100.0,
            at_limit: false,
            slack: false,
            remesh_events: 0,
            remesh_jump: 0.0,
            notices: Vec::new(),
        }
    }

    #[test]
    fn events_come_in_order() {
        let w = winch();
        assert_eq!(w.next_event(5.0, 50.0, 10, 1.0), Some((3.0, Event::Split)));
        assert_eq!(
            w.next_event(5.0, 99.0, 10, 1.0),
            Some((1.0, Event::Limit(100.0)))
        );
        assert_eq!(w.next_event(5.0, 50.0, 10, -1.0), Some((2.5, Event::Merge)));
        assert_eq!(
            w.next_event(2.0, 2.0, 1, -0.5),
            Some((2.0, Event::Limit(1.0)))
        );
        assert_eq!(w.next_event(5.0, 50.0, 10, 0.0), None);
    }

    #[test]
    fn limits_stop_the_winch() {
        let w = winch();
        assert_eq!(w.effective_rate(-2.0, 1.0), 0.0);
        assert_eq!(w.effective_rate(2.0, 1.0), 2.0);
        assert_eq!(w.effective_rate(2.0, 100.0), 0.0);
        assert_eq!(w.effective_rate(-2.0, 100.0), -2.0);
    }
}
