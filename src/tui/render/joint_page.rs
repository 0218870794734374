//! Paging the per-joint tables (gains, motors, margins) when a robot has more joints than
//! fit: the tables show a window of whole joints that holds the joint picked with `←`/`→`
//! for the signals, and their titles say which joints are shown.

use std::ops::Range;

/// The joints a table of `room` joint columns (or rows) shows, out of `n`: the page of
/// `room` joints that holds `focus`. All joints when they fit; at least one always.
pub fn window(n: usize, focus: usize, room: usize) -> Range<usize> {
    let room = room.max(1);
    if n <= room {
        return 0..n;
    }
    let start = (focus.min(n - 1) / room) * room;
    start..(start + room).min(n)
}

/// How many columns of `per_joint` cells fit in `width` after a fixed part of `fixed` cells.
pub fn room(width: u16, fixed: u16, per_joint: u16) -> usize {
    usize::from(width.saturating_sub(fixed) / per_joint.max(1))
}

/// A title's note of the joints shown, e.g. ` · J4-J6 of 6 ←/→`; empty when all are.
pub fn note(shown: &Range<usize>, n: usize) -> String {
    if shown.len() >= n {
        return String::new();
    }
    if shown.len() == 1 {
        return format!(" · J{} of {n} ←/→", shown.start + 1);
    }
    format!(" · J{}-J{} of {n} ←/→", shown.start + 1, shown.end)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_window_holds_the_focus_and_pages_by_whole_pages() {
        assert_eq!(window(3, 2, 6), 0..3);
        assert_eq!(window(6, 0, 4), 0..4);
        assert_eq!(window(6, 3, 4), 0..4);
        assert_eq!(window(6, 4, 4), 4..6);
        assert_eq!(window(6, 5, 0), 5..6);
        assert_eq!(window(6, 9, 3), 3..6);
        for n in 1..10 {
            for room in 0..10 {
                for focus in 0..n {
                    let w = window(n, focus, room);
                    assert!(w.contains(&focus) && w.end <= n && !w.is_empty());
                }
            }
        }
    }

    #[test]
    fn notes_name_the_joints_shown() {
        assert_eq!(note(&(0..3), 3), "");
        assert_eq!(note(&(3..6), 6), " · J4-J6 of 6 ←/→");
        assert_eq!(note(&(5..6), 6), " · J6 of 6 ←/→");
    }
}
