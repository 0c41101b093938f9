//! The study's frame times: every method compared at a sample count is timed in the same
//! rounds, interleaved, and every frame is divided by a fixed reference frame (the metronome)
//! timed around it, so a phase of the shared VM that slows all frames alike cancels.
//!
//! * **Rounds.** At one sample count and mode, a round renders every method of every lattice
//!   once, in table order on even rounds and in reverse on odd ones (a drift within a round
//!   then does not always favour the same methods). Rounds repeat until the interval of every
//!   method's median is within [`Rounds::target`] of it, between [`Rounds::min`] and
//!   [`Rounds::max`] rounds.
//! * **Metronome.** One fixed frame (CC trilinear, the study's iso view of Marschner–Lobb at
//!   the image-grid count) is rendered before the first round and after every round. A frame at
//!   position `i` of the `k` frames of a round is divided by the metronome interpolated to its
//!   place, `m₀ + (m₁ − m₀)·(i + ½)/k`, from the metronome frames `m₀` before and `m₁` after the
//!   round. Methods measured at different counts, minutes apart, are then compared in the same
//!   unit, turned back into milliseconds at the metronome's median over the whole study
//!   ([`Median::scaled`]).
//! * **Intervals.** The median of a method's normalised frames and its distribution-free
//!   interval ([`super::interval`]).

use super::config::Rounds;
use super::interval::Median;
use super::method::Method;
use crate::lattice::Lattice;
use crate::pipeline;
use crate::recon::FilterKind;
use crate::scene::{Plan, Scene};
use crate::volume::synth::Signal;

/// The fixed reference frame, and every time it was rendered.
pub struct Metronome {
    plan: Plan,
    /// ms of every metronome frame so far.
    pub frames: Vec<f64>,
}

impl Metronome {
    /// CC trilinear on Marschner–Lobb at `count` samples, in the study's iso view `scene`.
    pub fn new(scene: &Scene, count: usize) -> Metronome {
        let volume = super::renders::volume(Signal::ML, Lattice::Cc, count);
        let mut plan = scene
            .plan_volume(volume, Some(Signal::ML))
            .expect("the study's scene plans on CC");
        let m = Method::new(Lattice::Cc, FilterKind::Trilinear);
        plan.set_filter(m.filter, m.gradient)
            .expect("trilinear exists on CC");
        Metronome {
            plan,
            frames: Vec::new(),
        }
    }

    /// Renders the metronome frame once; its ms.
    fn tick(&mut self) -> f64 {
        let ms = pipeline::render_plan(&self.plan).ms;
        self.frames.push(ms);
        ms
    }

    /// The median metronome frame of the study so far, ms.
    pub fn median(&self) -> f64 {
        Median::of(&self.frames).map_or(f64::NAN, |m| m.median)
    }
}

/// One method to time: the index of its lattice's plan, and the method.
pub type Entry = (usize, Method);

/// Per entry: the median of its frames in metronome units, with its interval.
pub struct Timings {
    pub per_entry: Vec<Median>,
    /// Rounds run.
    pub rounds: usize,
}

/// Times `entries` on `plans` (each plan's mode and view already set) in interleaved rounds
/// around `metronome`, reporting each frame through `on` with `unit` of work.
pub fn interleaved(
    plans: &mut [Plan],
    entries: &[Entry],
    metronome: &mut Metronome,
    rounds: Rounds,
    on: &mut dyn FnMut(&str, u64),
    unit: u64,
) -> Timings {
    let k = entries.len();
    let mut normalised: Vec<Vec<f64>> = vec![Vec::new(); k];
    let mut before = metronome.tick();
    let mut ran = 0;
    for r in 0..rounds.max {
        let order: Vec<usize> = if r % 2 == 0 {
            (0..k).collect()
        } else {
            (0..k).rev().collect()
        };
        let mut ms = vec![0.0; k];
        for &e in &order {
            let (p, m) = entries[e];
            plans[p]
                .set_filter(m.filter, m.gradient)
                .expect("the method exists on its lattice");
            ms[e] = pipeline::render_plan(&plans[p]).ms;
            on(&format!("{} (frame times)", m.label()), unit);
        }
        let after = metronome.tick();
        for (pos, &e) in order.iter().enumerate() {
            let m = before + (after - before) * (pos as f64 + 0.5) / k as f64;
            normalised[e].push(ms[e] / m);
        }
        before = after;
        ran = r + 1;
        if ran >= rounds.min
            && normalised
                .iter()
                .all(|v| Median::of(v).is_some_and(|m| m.relative_half_width() <= rounds.target))
        {
            break;
        }
    }
    Timings {
        per_entry: normalised
            .iter()
            .map(|v| Median::of(v).expect("at least one round"))
            .collect(),
        rounds: ran,
    }
}
