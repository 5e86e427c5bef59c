//! The run context of one service process.

use std::sync::Arc;
use std::time::{Duration, Instant};

use brswarm_config::RunConfig;
use brswarm_msgs::{Bus, Command, Control, Health, ProcessKind, Publisher, Subscriber, topic};

use crate::{FlightWatch, ServiceArgs, ServiceError, Shutdown};

/// Period of `health` heartbeats (5 Hz).
pub const HEARTBEAT_PERIOD: Duration = Duration::from_millis(200);

/// How long a process stays on the bus after its last messages ([`ServiceContext::leave`]),
/// so that readers get them (iceoryx2 drops a departed publisher's unread samples).
pub const EXIT_LINGER: Duration = Duration::from_millis(200);

/// One service's view of the run: config, bus, heartbeat and control.
pub struct ServiceContext {
    /// The effective run config.
    pub config: RunConfig,
    /// The run's bus (node named after the process).
    pub bus: Bus,
    /// The process's signal flag.
    pub shutdown: Arc<Shutdown>,
    health_pub: Publisher<Health>,
    control_sub: Subscriber<Control>,
    health: Health,
    last_beat: Option<Instant>,
    stop: bool,
    land: bool,
    /// Set by [`outlive_flight`](Self::outlive_flight): a signal stops this process only
    /// once the drones are down.
    flight: Option<FlightWatch>,
    /// When the first signal was seen (for the outlive limit).
    signal_at: Option<Instant>,
}

impl ServiceContext {
    /// Installs the signal handler, loads the config, opens the bus as `process_name`
    /// and sends a first heartbeat. `agent` is the planner's agent id, if any.
    pub fn start(
        kind: ProcessKind,
        process_name: &str,
        agent: Option<usize>,
        args: &ServiceArgs,
    ) -> Result<Self, ServiceError> {
        let shutdown = Shutdown::install()?;
        brswarm_msgs::init_iceoryx_log_level();
        let config = RunConfig::load(&args.config, &args.set)?;
        let bus = Bus::open(&args.run_id, process_name)?;
        let health_pub = bus.publisher(topic::HEALTH)?;
        let control_sub = bus.subscriber(topic::CONTROL)?;
        let mut health = Health::new(kind);
        health.agent = agent.map_or(Health::NO_AGENT, |a| a as u32);
        let mut ctx = Self {
            config,
            bus,
            shutdown,
            health_pub,
            control_sub,
            health,
            last_beat: None,
            stop: false,
            land: false,
            flight: None,
            signal_at: None,
        };
        ctx.heartbeat()?;
        Ok(ctx)
    }

    /// Publishes a heartbeat if [`HEARTBEAT_PERIOD`] has passed since the last one.
    pub fn heartbeat(&mut self) -> Result<(), ServiceError> {
        if self.last_beat.is_some_and(|t| t.elapsed() < HEARTBEAT_PERIOD) {
            return Ok(());
        }
        self.beat_now()
    }

    /// Publishes a heartbeat now.
    pub fn beat_now(&mut self) -> Result<(), ServiceError> {
        self.health.header = self.bus.header(self.health.header.cycle);
        self.health.heartbeat += 1;
        self.health_pub.publish(&self.health)?;
        self.last_beat = Some(Instant::now());
        Ok(())
    }

    /// Counts an error, puts `error: <e>` in the heartbeat message and publishes it now,
    /// so the launcher's log of `health` says why this process is about to stop.
    pub fn report_error(&mut self, e: &dyn std::fmt::Display) -> Result<(), ServiceError> {
        self.health.errors += 1;
        self.health.set_message(&format!("error: {e}"));
        self.beat_now()
    }

    /// Reports `e` as [`report_error`](Self::report_error) does and hands it back, for
    /// `return Err(ctx.fail(e).into())` when a process cannot start (a failure to report
    /// is dropped: the error itself matters more).
    pub fn fail<E: std::fmt::Display>(&mut self, e: E) -> E {
        let _ = self.report_error(&e);
        e
    }

    /// Leaves the run: a last heartbeat saying `message`, then [`EXIT_LINGER`] on the bus
    /// so that readers get the last messages.
    pub fn leave(&mut self, message: &str) -> Result<(), ServiceError> {
        self.health.set_message(message);
        self.beat_now()?;
        std::thread::sleep(EXIT_LINGER);
        Ok(())
    }

    /// Mutable access to the heartbeat payload (errors, deadline misses, message, cycle).
    pub fn health_mut(&mut self) -> &mut Health {
        &mut self.health
    }

    /// From now on a signal (SIGTERM, SIGHUP, one SIGINT) stops this process only once the
    /// drones are down ([`flight_down`](crate::flight_down): every drone reported down on
    /// `bridge/safety`, no bridge or lander left, or [`OUTLIVE_LIMIT`](crate::OUTLIVE_LIMIT));
    /// a `stop` command or a second SIGINT still stops it at once. For the recorder (the
    /// landing must be in the file) and mocap (the bridge confirms touch-down by mocap).
    pub fn outlive_flight(&mut self) -> Result<(), ServiceError> {
        self.flight = Some(FlightWatch::open(&self.bus)?);
        Ok(())
    }

    /// Reads pending control commands; true when the process should stop (a `stop`
    /// command, or a signal; after [`outlive_flight`](Self::outlive_flight), a signal once
    /// the drones are down).
    pub fn should_stop(&mut self) -> Result<bool, ServiceError> {
        self.poll_control()?;
        if self.stop {
            return Ok(true);
        }
        if !self.shutdown.is_requested() {
            return Ok(false);
        }
        let Some(watch) = self.flight.as_mut() else { return Ok(true) };
        if self.shutdown.emergency_requested() {
            return Ok(true);
        }
        watch.poll()?;
        let first = self.signal_at.is_none();
        let at = *self.signal_at.get_or_insert_with(Instant::now);
        if first {
            let what = self.shutdown.cause().map_or("a shutdown request", |k| k.name());
            eprintln!("{what}: going on until every drone is down (at most {} s)", crate::OUTLIVE_LIMIT.as_secs());
        }
        match watch.down(at) {
            Some(why) => {
                eprintln!("stopping after the signal: {why}");
                Ok(true)
            }
            None => Ok(false),
        }
    }

    /// True once a `land` (or `stop`) command arrived, or a signal.
    pub fn should_land(&mut self) -> Result<bool, ServiceError> {
        self.poll_control()?;
        Ok(self.land || self.stop || self.shutdown.is_requested())
    }

    fn poll_control(&mut self) -> Result<(), ServiceError> {
        while let Some(c) = self.control_sub.try_receive()? {
            match c.command() {
                Ok(Command::Stop) => self.stop = true,
                Ok(Command::Land | Command::Emergency) => self.land = true,
                Ok(Command::Start) | Err(_) => {}
            }
        }
        Ok(())
    }
}
