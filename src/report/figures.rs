//! The report's figures: the front and its history, and the chosen design's time series
//! (the counterparts of the paper's Figs. 11-19).

use anyhow::Result;

use super::front::{vector, Picks, Run};
use super::plot::{line_svg, scatter3d_svg, scatter_svg, Axes, Group, Marker, Series};
use crate::sim::trace::{JointSeries, Trace};

/// One rendered figure: its file name in the output directory and its caption.
pub struct Figure {
    pub file: String,
    pub caption: String,
    pub svg: String,
}

const F: [&str; 3] = [
    "f1 energy (W^2 s, log scale)",
    "f2 tracking error (rad^2 s)",
    "f3 drive-train weight: motors + catalog reducers (kg)",
];

/// Pairwise projections and a 3-D view of the front, S1, S2 and the knee marked, then the
/// hypervolume history when there is one.
pub fn front_figures(run: &Run, picks: &Picks) -> Result<Vec<Figure>> {
    let pts: Vec<([f64; 3], bool)> = run
        .front
        .designs
        .iter()
        .filter_map(|d| d.objectives.as_ref())
        .map(|o| {
            let f = vector(o);
            ([f[0].log10(), f[1], f[2]], o.feasible)
        })
        .collect();
    let at = |k: usize| pts[k].0;
    let groups = |proj: &dyn Fn([f64; 3]) -> (f64, f64)| {
        front_groups(&pts, picks, &|k| proj(at(k)), &|p| proj(p))
    };
    let mut figs = Vec::new();
    for (file, i, j) in [
        ("front-f1-f2.svg", 0, 1),
        ("front-f1-f3.svg", 0, 2),
        ("front-f2-f3.svg", 1, 2),
    ] {
        let mut axes = Axes::new(
            &format!("Pareto front: f{} vs f{}", i + 1, j + 1),
            F[i],
            F[j],
        );
        if i == 0 {
            axes = axes.log_x();
        }
        figs.push(Figure {
            file: file.into(),
            caption: format!("Pareto front, f{} against f{}", j + 1, i + 1),
            svg: scatter_svg(&axes, &groups(&|p| (p[i], p[j])))?,
        });
    }
    let g3 = front_groups(&pts, picks, &|k| tuple3(at(k)), &tuple3);
    figs.push(Figure {
        file: "front-3d.svg".into(),
        caption: "Pareto front in objective space (3-D view; f1 as log10)".into(),
        svg: scatter3d_svg(
            "Pareto front (3-D)",
            ["log10 f1 (W^2 s)", "f2 (rad^2 s)", "f3 (kg)"],
            &g3,
        )?,
    });
    if !run.history.is_empty() {
        figs.push(history_figure(run)?);
    }
    Ok(figs)
}

fn tuple3(p: [f64; 3]) -> (f64, f64, f64) {
    (p[0], p[1], p[2])
}

/// Feasible and infeasible members, then S1, S2 and the knee as their own groups.
fn front_groups<P>(
    pts: &[([f64; 3], bool)],
    picks: &Picks,
    pick: &dyn Fn(usize) -> P,
    proj: &dyn Fn([f64; 3]) -> P,
) -> Vec<Group<P>> {
    let members = |feasible: bool| {
        pts.iter()
            .filter(|p| p.1 == feasible)
            .map(|p| proj(p.0))
            .collect::<Vec<P>>()
    };
    let mut out = vec![Group {
        label: "front (feasible)".into(),
        marker: Marker::Dot,
        points: members(true),
    }];
    let infeasible = members(false);
    if !infeasible.is_empty() {
        out.push(Group {
            label: "front (infeasible)".into(),
            marker: Marker::Dot,
            points: infeasible,
        });
    }
    for (label, marker, k) in [
        ("S1 (min energy)", Marker::Triangle, picks.s1),
        ("S2 (min tracking)", Marker::Cross, picks.s2),
        ("knee", Marker::Circle, picks.knee),
    ] {
        out.push(Group {
            label: label.into(),
            marker,
            points: vec![pick(k)],
        });
    }
    out
}

fn history_figure(run: &Run) -> Result<Figure> {
    let hv: Vec<(f64, f64)> = run
        .history
        .iter()
        .map(|r| (r.generation as f64, r.hypervolume))
        .collect();
    let axes = Axes::new(
        "Hypervolume by generation",
        "generation (-)",
        "hypervolume (normalized objective space, -)",
    );
    let series = [Series {
        label: "hypervolume".into(),
        points: hv,
    }];
    Ok(Figure {
        file: "history-hypervolume.svg".into(),
        caption: "Hypervolume of the front by generation".into(),
        svg: line_svg(&axes, &series)?,
    })
}

/// A per-joint signal: the figure's file, title, y label and the field it reads.
struct Signal {
    file: &'static str,
    title: &'static str,
    y_label: &'static str,
    paper: &'static str,
    pick: fn(&JointSeries) -> Vec<&[f64]>,
    names: &'static [&'static str],
}

const SIGNALS: [Signal; 7] = [
    Signal {
        file: "joint-errors.svg",
        title: "Position errors e = q* - q",
        y_label: "position error (rad)",
        paper: "Fig. 12",
        pick: |j| vec![&j.e],
        names: &["e"],
    },
    Signal {
        file: "joint-velocities.svg",
        title: "Joint velocities",
        y_label: "joint velocity (rad/s)",
        paper: "Fig. 12",
        pick: |j| vec![&j.qd],
        names: &["qdot"],
    },
    Signal {
        file: "currents-qd.svg",
        title: "q- and d-axis currents",
        y_label: "current (A)",
        paper: "Fig. 15",
        pick: |j| vec![&j.iq, &j.id],
        names: &["i_q", "i_d"],
    },
    Signal {
        file: "voltage-d.svg",
        title: "d-axis voltages",
        y_label: "v_d (V)",
        paper: "Fig. 15",
        pick: |j| vec![&j.vd],
        names: &["v_d"],
    },
    Signal {
        file: "voltage-q.svg",
        title: "q-axis voltages",
        y_label: "v_q (V)",
        paper: "Fig. 16",
        pick: |j| vec![&j.vq],
        names: &["v_q"],
    },
    Signal {
        file: "motor-torques.svg",
        title: "Motor torques T_m",
        y_label: "motor torque (N m)",
        paper: "Fig. 18",
        pick: |j| vec![&j.tm],
        names: &["T_m"],
    },
    Signal {
        file: "load-torques.svg",
        title: "Load torques tau_a",
        y_label: "load torque at the joint (N m)",
        paper: "Fig. 19",
        pick: |j| vec![&j.tau],
        names: &["tau"],
    },
];

fn against_time(t: &[f64], y: &[f64]) -> Vec<(f64, f64)> {
    t.iter().copied().zip(y.iter().copied()).collect()
}

/// The chosen design's time series; `tcp` is the TCP position at each sample.
pub fn trace_figures(trace: &Trace, tcp: &[[f64; 3]]) -> Result<Vec<Figure>> {
    let time = "time (s)";
    let mut figs = Vec::new();
    for s in &SIGNALS {
        let mut series = Vec::new();
        for (k, j) in trace.joints.iter().enumerate() {
            for (name, y) in s.names.iter().zip((s.pick)(j)) {
                series.push(Series {
                    label: format!("{name}, joint {}", k + 1),
                    points: against_time(&trace.t, y),
                });
            }
        }
        figs.push(Figure {
            file: s.file.into(),
            caption: format!("{} (paper: {})", s.title, s.paper),
            svg: line_svg(&Axes::new(s.title, time, s.y_label), &series)?,
        });
    }
    for (k, j) in trace.joints.iter().enumerate() {
        let series: Vec<Series> = ["a", "b", "c"]
            .iter()
            .zip(&j.v_abc)
            .map(|(p, v)| Series {
                label: format!("v_{p}"),
                points: against_time(&trace.t, v),
            })
            .collect();
        let title = format!("Three-phase voltages, motor {}", k + 1);
        figs.push(Figure {
            file: format!("voltage-abc-{}.svg", k + 1),
            caption: format!("{title} (paper: Fig. 17)"),
            svg: line_svg(&Axes::new(&title, time, "phase voltage (V)"), &series)?,
        });
    }
    figs.extend(tcp_figures(&trace.t, tcp)?);
    Ok(figs)
}

fn tcp_figures(t: &[f64], tcp: &[[f64; 3]]) -> Result<Vec<Figure>> {
    let coord = |i: usize| tcp.iter().map(|p| p[i]).collect::<Vec<f64>>();
    let (x, y, z) = (coord(0), coord(1), coord(2));
    let xyz: Vec<Series> = [("x", &x), ("y", &y), ("z", &z)]
        .iter()
        .map(|(n, v)| Series {
            label: format!("TCP {n}"),
            points: against_time(t, v),
        })
        .collect();
    let path = |a: &[f64], b: &[f64]| {
        vec![Series {
            label: "TCP path P1 to P2".into(),
            points: a.iter().copied().zip(b.iter().copied()).collect(),
        }]
    };
    let views = [
        ("tcp-path-xy.svg", "top view x-y", "y (m)", path(&x, &y)),
        ("tcp-path-xz.svg", "side view x-z", "z (m)", path(&x, &z)),
    ];
    let mut figs = vec![Figure {
        file: "tcp-vs-time.svg".into(),
        caption: "TCP coordinates against time (paper: Fig. 13)".into(),
        svg: line_svg(
            &Axes::new("TCP position", "time (s)", "TCP coordinate (m)"),
            &xyz,
        )?,
    }];
    for (file, view, y_label, series) in views {
        let title = format!("TCP path, {view}");
        figs.push(Figure {
            file: file.into(),
            caption: format!("{title} (paper: Fig. 14)"),
            svg: line_svg(&Axes::new(&title, "x (m)", y_label), &series)?,
        });
    }
    Ok(figs)
}

/// A further load case's figures: file names prefixed `case-<name>-` (characters other than
/// letters, digits, `-` and `_` as `_`), captions by the case's name.
pub fn case_figures(case: &str, figs: Vec<Figure>) -> Vec<Figure> {
    let safe = crate::util::file_safe(case);
    figs.into_iter()
        .map(|f| Figure {
            file: format!("case-{safe}-{}", f.file),
            caption: format!("Case {case}: {}", f.caption),
            svg: f.svg,
        })
        .collect()
}
