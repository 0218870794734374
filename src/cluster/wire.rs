//! The messages between ranks, as flat `u64` words: a float travels as its bit pattern, so
//! every value (NaN and infinities included) arrives bit for bit, whatever the problem's
//! number of variables, objectives or constraints.

use crate::moo::Evaluation;

/// A contiguous run of a batch's designs sent to one rank: `[batch, start, count, dim, x...]`.
#[derive(Debug, Clone, PartialEq)]
pub struct Work {
    /// The batch's number, so that a late answer to an abandoned batch is told apart.
    pub batch: u64,
    /// Index of the first design in the batch.
    pub start: usize,
    pub xs: Vec<Vec<f64>>,
}

/// A rank's answer to a [`Work`]: `[batch, start, busy, count, then per design m, c, f...,
/// g..., then each design's label]`.
#[derive(Debug, Clone, PartialEq)]
pub struct Done {
    pub batch: u64,
    pub start: usize,
    /// Nanoseconds the rank spent evaluating the chunk: rank 0 sizes chunks from it and
    /// reports each rank's load.
    pub busy_ns: u64,
    pub evaluations: Vec<Evaluation>,
}

/// Why a message could not be read: a truncated or garbled one (never expected between
/// ranks running the same binary).
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("malformed {0} message")]
pub struct Malformed(&'static str);

pub fn encode_work(batch: u64, start: usize, xs: &[&[f64]]) -> Vec<u64> {
    let dim = xs.first().map_or(0, |x| x.len());
    let mut words = Vec::with_capacity(4 + xs.len() * dim);
    words.extend([batch, start as u64, xs.len() as u64, dim as u64]);
    for x in xs {
        words.extend(x.iter().map(|v| v.to_bits()));
    }
    words
}

pub fn decode_work(words: &[u64]) -> Result<Work, Malformed> {
    let bad = || Malformed("work");
    let [batch, start, count, dim, rest @ ..] = words else {
        return Err(bad());
    };
    let (count, dim) = (size(*count).ok_or_else(bad)?, size(*dim).ok_or_else(bad)?);
    if count.checked_mul(dim) != Some(rest.len()) {
        return Err(bad());
    }
    let xs = if dim == 0 {
        vec![Vec::new(); count]
    } else {
        rest.chunks(dim).map(|c| floats(c)).collect()
    };
    Ok(Work {
        batch: *batch,
        start: size(*start).ok_or_else(bad)?,
        xs,
    })
}

pub fn encode_done(batch: u64, start: usize, busy_ns: u64, evaluations: &[Evaluation]) -> Vec<u64> {
    let mut words = vec![batch, start as u64, busy_ns, evaluations.len() as u64];
    for e in evaluations {
        words.extend([e.objectives.len() as u64, e.constraints.len() as u64]);
        words.extend(
            e.objectives
                .iter()
                .chain(&e.constraints)
                .map(|v| v.to_bits()),
        );
    }
    // the labels last, so that the layout before them is the one of unlabelled results
    words.extend(evaluations.iter().map(|e| u64::from(e.label)));
    words
}

pub fn decode_done(words: &[u64]) -> Result<Done, Malformed> {
    let bad = || Malformed("result");
    let [batch, start, busy_ns, count, body @ ..] = words else {
        return Err(bad());
    };
    let mut rest: &[u64] = body;
    let count = size(*count).ok_or_else(bad)?;
    // every evaluation takes at least its two length words and its label
    let mut evaluations = Vec::with_capacity(count.min(rest.len() / 3));
    for _ in 0..count {
        let [m, c, tail @ ..] = rest else {
            return Err(bad());
        };
        let (m, c) = (size(*m).ok_or_else(bad)?, size(*c).ok_or_else(bad)?);
        let n = m
            .checked_add(c)
            .filter(|&n| n <= tail.len())
            .ok_or_else(bad)?;
        evaluations.push(Evaluation::new(floats(&tail[..m]), floats(&tail[m..n])));
        rest = &tail[n..];
    }
    if rest.len() != count {
        return Err(bad());
    }
    for (e, &label) in evaluations.iter_mut().zip(rest) {
        e.label = u32::try_from(label).map_err(|_| bad())?;
    }
    Ok(Done {
        batch: *batch,
        start: size(*start).ok_or_else(bad)?,
        busy_ns: *busy_ns,
        evaluations,
    })
}

/// A rank's whole answer: what each design of the chunk cost (seconds of one thread), then
/// the [`Done`] words: `[count, cost...,` then the done words`]`. The costs are a part of
/// their own, so that the done encoding stays as it is.
pub fn encode_answer(costs: &[f64], done: &[u64]) -> Vec<u64> {
    let mut words = Vec::with_capacity(1 + costs.len() + done.len());
    words.push(costs.len() as u64);
    words.extend(costs.iter().map(|c| c.to_bits()));
    words.extend_from_slice(done);
    words
}

/// The costs and the [`Done`] of an answer; refused unless there is one cost per design.
pub fn decode_answer(words: &[u64]) -> Result<(Vec<f64>, Done), Malformed> {
    let bad = || Malformed("answer");
    let [count, rest @ ..] = words else {
        return Err(bad());
    };
    let count = size(*count).filter(|&n| n <= rest.len()).ok_or_else(bad)?;
    let done = decode_done(&rest[count..])?;
    if done.evaluations.len() != count {
        return Err(bad());
    }
    Ok((floats(&rest[..count]), done))
}

fn size(word: u64) -> Option<usize> {
    usize::try_from(word).ok()
}

fn floats(words: &[u64]) -> Vec<f64> {
    words.iter().map(|&w| f64::from_bits(w)).collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn work_round_trips_bit_for_bit() {
        let a = [1.5, -0.0, f64::NAN];
        let b = [f64::INFINITY, 1e-310, 3.0];
        let words = encode_work(7, 40, &[&a, &b]);
        let work = decode_work(&words).unwrap();
        assert_eq!((work.batch, work.start, work.xs.len()), (7, 40, 2));
        let bits = |x: &[f64]| x.iter().map(|v| v.to_bits()).collect::<Vec<_>>();
        assert_eq!(bits(&work.xs[0]), bits(&a));
        assert_eq!(bits(&work.xs[1]), bits(&b));
    }

    #[test]
    fn results_of_any_shape_round_trip() {
        let evaluations = vec![
            Evaluation {
                objectives: vec![1.0, f64::NEG_INFINITY],
                constraints: vec![],
                label: 0,
            },
            Evaluation {
                objectives: vec![2.0],
                constraints: vec![-0.5, 0.25, f64::NAN],
                label: 7,
            },
        ];
        let done = decode_done(&encode_done(3, 9, 1234, &evaluations)).unwrap();
        assert_eq!((done.batch, done.start, done.busy_ns), (3, 9, 1234));
        assert_eq!(done.evaluations[0], evaluations[0]);
        assert_eq!(done.evaluations[1].objectives, evaluations[1].objectives);
        assert_eq!(done.evaluations[1].label, 7);
        assert!(done.evaluations[1].constraints[2].is_nan());
    }

    #[test]
    fn an_answer_carries_one_cost_per_design() {
        let e = Evaluation::new(vec![1.0], vec![]);
        let done = encode_done(2, 4, 99, &[e.clone(), e.clone()]);
        let (costs, back) = decode_answer(&encode_answer(&[0.25, f64::NAN], &done)).unwrap();
        assert_eq!(costs[0], 0.25);
        assert!(costs[1].is_nan());
        assert_eq!((back.start, back.evaluations.len()), (4, 2));
        assert!(decode_answer(&encode_answer(&[0.25], &done)).is_err());
        assert!(decode_answer(&[5, 1, 2]).is_err());
        assert!(decode_answer(&[]).is_err());
    }

    #[test]
    fn truncated_or_padded_messages_are_refused() {
        let words = encode_work(1, 0, &[&[1.0, 2.0]]);
        assert!(decode_work(&words[..words.len() - 1]).is_err());
        assert!(decode_work(&[1, 0]).is_err());
        let e = Evaluation {
            objectives: vec![1.0],
            constraints: vec![2.0],
            label: 3,
        };
        let mut words = encode_done(1, 0, 5, &[e]);
        words.push(0);
        assert!(decode_done(&words).is_err());
        assert!(decode_done(&words[..words.len() - 2]).is_err());
        assert!(decode_done(&[1, 0, 5, u64::MAX, u64::MAX, 0]).is_err());
        // a label that is no u32, and a result without its label
        let mut words = encode_done(1, 0, 5, &[Evaluation::new(vec![1.0], vec![])]);
        *words.last_mut().unwrap() = u64::MAX;
        assert!(decode_done(&words).is_err());
        assert!(decode_done(&words[..words.len() - 1]).is_err());
    }
}
