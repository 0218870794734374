//! The filter dialog (`f`): caps on each objective and a floor on the worst margin, typed in
//! the units the explorer shows (W²s, rad²s, kg; the margin as a fraction of its limit).

use super::front::Filter;

/// The fields of the dialog, in order: f1, f2, f3 caps, then the margin floor.
pub const FIELDS: [&str; 4] = [
    "f1 energy ≤ [W²s]",
    "f2 tracking ≤ [rad²s]",
    "f3 drive train ≤ [kg]",
    "worst margin ≥",
];

/// The dialog being edited: one text per field, blank for no bound.
#[derive(Debug, Clone, PartialEq)]
pub struct FilterDialog {
    pub fields: [String; 4],
    pub focus: usize,
    /// Why the last Enter was refused.
    pub error: Option<String>,
}

impl FilterDialog {
    pub fn new(filter: &Filter) -> Self {
        let text = |v: Option<f64>| v.map(|v| v.to_string()).unwrap_or_default();
        FilterDialog {
            fields: [
                text(filter.max[0]),
                text(filter.max[1]),
                text(filter.max[2]),
                text(filter.min_margin),
            ],
            focus: 0,
            error: None,
        }
    }

    /// The filter the fields describe, or which field does not read as a number.
    pub fn filter(&self) -> Result<Filter, String> {
        let mut values = [None; 4];
        for (k, text) in self.fields.iter().enumerate() {
            let t = text.trim();
            if t.is_empty() {
                continue;
            }
            match t.parse::<f64>() {
                Ok(v) if v.is_finite() => values[k] = Some(v),
                _ => return Err(format!("{}: {t:?} is not a number", FIELDS[k])),
            }
        }
        Ok(Filter {
            max: [values[0], values[1], values[2]],
            min_margin: values[3],
        })
    }
}
