//! The run loop: a [`SimWorld`], an [`Agent`] and the world's virtual tutor stepped together,
//! one logic-loop cycle at a time.
//!
//! Per cycle, in this order:
//!
//! 1. the agent steps on the percept the world delivered at the end of the previous cycle
//!    (at cycle 0, the percept after `reset(seed)`), consulting the tutor last (S0 M9);
//! 2. the world obeys the command for one cycle and reports the pose, the events and the next
//!    percept;
//! 3. every [`Observer`] sees the agent's [`CycleRecord`] and the world's [`Step`].
//!
//! The agent gets the accelerator planes of the scenario's `[planes]` table
//! ([`crate::planes::build_planes`]).
//!
//! The loop is deterministic for a given resolved scenario: all randomness comes from the
//! scenario's seed (the agent's generator and the world's reset).

use xmmm_core::world::{MotorAction, Percept, Tutor};
use xmmm_core::{Agent, CycleRecord};
use xmmm_sim::{SimWorld, SimmyTutor, Step, TroopyTutor, World, WorldKind};

use crate::error::EvalError;
use crate::planes::{PlanesSection, build_planes};
use crate::scenario::ResolvedScenario;

/// The world's tutor, chosen by the world kind.
#[derive(Clone, Debug)]
pub enum WorldTutor {
    /// The Troopy arena's tutor.
    Troopy(TroopyTutor),
    /// The Simmy room's tutor.
    Simmy(SimmyTutor),
}

impl WorldTutor {
    /// Switch guidance on or off (an experiment protocol's choice).
    pub fn set_enabled(&mut self, enabled: bool) {
        match self {
            WorldTutor::Troopy(t) => t.config_mut().enabled = enabled,
            WorldTutor::Simmy(t) => t.config_mut().enabled = enabled,
        }
    }
}

impl Tutor for WorldTutor {
    fn guide(&mut self, prime_drive: &str, urgency: f32) -> Option<MotorAction> {
        match self {
            WorldTutor::Troopy(t) => t.guide(prime_drive, urgency),
            WorldTutor::Simmy(t) => t.guide(prime_drive, urgency),
        }
    }
}

/// What an observer sees each cycle.
pub struct CycleView<'a> {
    /// What the agent felt and did.
    pub record: &'a CycleRecord,
    /// What the world did with the command (pose and events at the end of the cycle).
    pub step: &'a Step,
    /// The agent after the cycle (read-only).
    pub agent: &'a Agent,
    /// The world after the cycle (read-only).
    pub world: &'a SimWorld,
}

/// A per-cycle hook: trace writers, metrics, progress bars, experiments.
pub trait Observer {
    /// Called once per cycle, after the world has stepped. An error stops the run.
    fn on_cycle(&mut self, view: &CycleView<'_>) -> Result<(), EvalError>;
}

impl<F: FnMut(&CycleView<'_>) -> Result<(), EvalError>> Observer for F {
    fn on_cycle(&mut self, view: &CycleView<'_>) -> Result<(), EvalError> {
        self(view)
    }
}

/// A world, an agent and a tutor, ready to step.
pub struct Run {
    world: SimWorld,
    agent: Agent,
    tutor: WorldTutor,
    percept: Percept,
    last_step: Step,
    /// The scenario's planes, built again for a replacement agent.
    planes: PlanesSection,
}

impl std::fmt::Debug for Run {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Run")
            .field("world", &self.world)
            .field("cycle", &self.agent.state().cycle)
            .finish_non_exhaustive()
    }
}

impl Run {
    /// Build the world, the agent (empty Association Database) and the tutor of a scenario.
    pub fn new(resolved: &ResolvedScenario) -> Result<Self, EvalError> {
        let s = &resolved.scenario;
        let context = || format!("{}: world", resolved.source_name);
        let mut world =
            SimWorld::new(resolved.layout.clone(), resolved.world_config.clone()).map_err(|source| EvalError::Sim {
                context: context(),
                source,
            })?;
        let percept = world.reset(s.seed);
        let mut agent = Agent::new(
            s.params.clone(),
            resolved.spec.clone(),
            world.percept_spec().clone(),
            s.seed,
        )?;
        agent.set_planes(build_planes(&s.planes));
        let tutor = match world.kind() {
            WorldKind::Troopy => TroopyTutor::new(&world, resolved.tutor.clone()).map(WorldTutor::Troopy),
            WorldKind::Simmy => SimmyTutor::new(&world, resolved.tutor.clone()).map(WorldTutor::Simmy),
        }
        .map_err(|source| EvalError::Sim {
            context: context(),
            source,
        })?;
        let mut last_step = Step {
            observation: percept.clone(),
            ..Default::default()
        };
        last_step.info.pose = world.pose();
        Ok(Self {
            world,
            agent,
            tutor,
            percept,
            last_step,
            planes: s.planes.clone(),
        })
    }

    /// The agent.
    pub fn agent(&self) -> &Agent {
        &self.agent
    }

    /// The agent, for experiments that intervene (seeding, sleep, checkpoints).
    pub fn agent_mut(&mut self) -> &mut Agent {
        &mut self.agent
    }

    /// Replace the agent (a checkpoint loaded to continue in this world); the new agent must
    /// have been built for this world's channels. It gets the scenario's planes (fresh: they
    /// index its database on first use). Returns the agent it replaced.
    pub fn replace_agent(&mut self, mut agent: Agent) -> Result<Agent, EvalError> {
        if agent.percept_spec() != self.world.percept_spec() {
            return Err(EvalError::Protocol(
                "the replacement agent was built for different channels than this world's".into(),
            ));
        }
        agent.set_planes(build_planes(&self.planes));
        Ok(std::mem::replace(&mut self.agent, agent))
    }

    /// The world.
    pub fn world(&self) -> &SimWorld {
        &self.world
    }

    /// The world, for experiments that intervene (moving food, changing the rewarding button).
    pub fn world_mut(&mut self) -> &mut SimWorld {
        &mut self.world
    }

    /// The tutor.
    pub fn tutor_mut(&mut self) -> &mut WorldTutor {
        &mut self.tutor
    }

    /// The world's last step (after construction: the reset percept and start pose).
    pub fn last_step(&self) -> &Step {
        &self.last_step
    }

    /// One cycle: agent, then world, then `observer`.
    pub fn step(&mut self, observer: &mut dyn Observer) -> Result<(), EvalError> {
        let cycle = self.agent.state().cycle;
        let rec = self
            .agent
            .step(&self.percept, &mut self.tutor)
            .map_err(|source| EvalError::Step { cycle, source })?;
        let command = rec.command;
        self.last_step = self.world.step(&command);
        self.percept.clone_from(&self.last_step.observation);
        let view = CycleView {
            record: self.agent.record(),
            step: &self.last_step,
            agent: &self.agent,
            world: &self.world,
        };
        observer.on_cycle(&view)
    }

    /// Take the world's current percept as the next cycle's input (after the world was changed
    /// by hand, for example a robot placed at a start pose).
    pub fn refresh_percept(&mut self) {
        self.percept = self.world.observe();
    }

    /// `cycles` cycles, each seen by `observer`.
    pub fn run(&mut self, cycles: u64, observer: &mut dyn Observer) -> Result<(), EvalError> {
        for _ in 0..cycles {
            self.step(observer)?;
        }
        Ok(())
    }
}
