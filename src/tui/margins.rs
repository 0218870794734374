//! Which margin rows the design view's margins pane and the compare sheet list.

use crate::design::{Constraint, Margin};

/// The paper's constraints (eqs. 57-65 and the settling band) always, then any other
/// constraint the margins carry (the joint limits, reducer ratings), in their order, so that
/// new kinds of margin appear without a change here.
pub fn margin_rows<'a>(margins: impl IntoIterator<Item = &'a Margin>) -> Vec<Constraint> {
    let mut rows = Constraint::ALL.to_vec();
    for m in margins {
        if !rows.contains(&m.constraint) {
            rows.push(m.constraint);
        }
    }
    rows
}

#[cfg(test)]
mod tests {
    use super::*;

    fn margin(constraint: Constraint, joint: usize) -> Margin {
        Margin {
            constraint,
            joint,
            value: 1.0,
            limit: 2.0,
            margin: 0.5,
        }
    }

    #[test]
    fn rows_are_the_papers_then_the_others_in_their_order() {
        assert_eq!(margin_rows(&[]), Constraint::ALL.to_vec());
        let margins = [
            margin(Constraint::MaxTorque, 0),
            margin(Constraint::JointEffort, 1),
            margin(Constraint::JointPosition, 0),
            margin(Constraint::JointEffort, 0),
        ];
        let rows = margin_rows(&margins);
        assert_eq!(rows.len(), Constraint::ALL.len() + 2);
        assert_eq!(
            rows[Constraint::ALL.len()..],
            [Constraint::JointEffort, Constraint::JointPosition]
        );
    }
}
