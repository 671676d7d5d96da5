//! What receives a run's steps and events: the trace, the recording, the series, progress.

use super::{Event, StepSample, Summary};
use crate::setup::Setup;
use crate::sim::World;

/// Receives what a run produces (trace, recording, progress).
pub trait Observer<const N: usize> {
    fn start(&mut self, _setup: &Setup<N>, _world: &World<N>) -> std::io::Result<()> {
        Ok(())
    }
    /// A step's sample, with the world as the step left it.
    fn step(&mut self, sample: &StepSample<N>, world: &World<N>) -> std::io::Result<()>;
    fn event(&mut self, _t: f64, _event: &Event) -> std::io::Result<()> {
        Ok(())
    }
    fn finish(&mut self, _summary: &Summary) -> std::io::Result<()> {
        Ok(())
    }
}

/// An observer that keeps nothing.
pub struct NoObserver;

impl<const N: usize> Observer<N> for NoObserver {
    fn step(&mut self, _sample: &StepSample<N>, _world: &World<N>) -> std::io::Result<()> {
        Ok(())
    }
}

/// Forwards to several observers.
pub struct Observers<'a, const N: usize>(pub Vec<&'a mut dyn Observer<N>>);

impl<const N: usize> Observer<N> for Observers<'_, N> {
    fn start(&mut self, setup: &Setup<N>, world: &World<N>) -> std::io::Result<()> {
        self.0.iter_mut().try_for_each(|o| o.start(setup, world))
    }
    fn step(&mut self, sample: &StepSample<N>, world: &World<N>) -> std::io::Result<()> {
        self.0.iter_mut().try_for_each(|o| o.step(sample, world))
    }
    fn event(&mut self, t: f64, event: &Event) -> std::io::Result<()> {
        self.0.iter_mut().try_for_each(|o| o.event(t, event))
    }
    fn finish(&mut self, summary: &Summary) -> std::io::Result<()> {
        self.0.iter_mut().try_for_each(|o| o.finish(summary))
    }
}
