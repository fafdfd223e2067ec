//! The progress display on stderr: a bar over a fixed number of steps, or a
//! spinner with step, simulated time and kinetic energy while running until
//! settled. Drawn only when stderr is a terminal and `--quiet` is not given,
//! and redrawn at most ten times a second whatever the step time.

use indicatif::{ProgressBar, ProgressDrawTarget, ProgressStyle};
use muslin_core::Simulation;
use std::io::IsTerminal;
use std::time::{Duration, Instant};

/// Time between redraws.
const REDRAW: Duration = Duration::from_millis(100);

pub struct Progress {
    bar: Option<ProgressBar>,
    last_draw: Instant,
}

impl Progress {
    /// A bar over `steps` steps, or a spinner when `steps` is `None`
    /// (until settled, with `max_steps` as the cap shown).
    pub fn new(quiet: bool, steps: Option<u64>, max_steps: u64) -> Progress {
        let bar = (!quiet && std::io::stderr().is_terminal()).then(|| {
            let bar = match steps {
                Some(n) => ProgressBar::with_draw_target(Some(n), ProgressDrawTarget::stderr())
                    .with_style(
                        ProgressStyle::with_template(
                            "{bar:40} {pos}/{len} steps, {elapsed} elapsed, ETA {eta} {msg}",
                        )
                        .unwrap_or_else(|_| ProgressStyle::default_bar()),
                    ),
                None => ProgressBar::with_draw_target(None, ProgressDrawTarget::stderr())
                    .with_style(
                        ProgressStyle::with_template("{spinner} {msg} ({elapsed})")
                            .unwrap_or_else(|_| ProgressStyle::default_spinner()),
                    ),
            };
            if steps.is_none() {
                bar.set_message(format!("settling, at most {max_steps} steps"));
            }
            bar
        });
        Progress {
            bar,
            last_draw: Instant::now(),
        }
    }

    /// Called after every step; redraws when enough time has passed.
    pub fn update(&mut self, sim: &Simulation) {
        let Some(bar) = &self.bar else { return };
        if self.last_draw.elapsed() < REDRAW {
            return;
        }
        self.last_draw = Instant::now();
        let step = sim.state.step;
        let per_kg = sim.last_step().kinetic_energy / sim.model.total_mass();
        if bar.length().is_some() {
            bar.set_position(step);
            bar.set_message(format!("KE {per_kg:.1e} J/kg"));
        } else {
            bar.set_message(format!(
                "step {step}, t = {:.3} s, KE {per_kg:.1e} J/kg",
                sim.state.time
            ));
            bar.tick();
        }
    }

    pub fn finish(&self) {
        if let Some(bar) = &self.bar {
            bar.finish_and_clear();
        }
    }
}
