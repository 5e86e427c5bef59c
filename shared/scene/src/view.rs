//! [`RunView`]: turns the raw payloads of a run into the Foxglove channels.

use std::collections::BTreeMap;

use brswarm_game::{Aabb, Game};
use brswarm_msgs::{IbrStrategy, MocapState, Plan, SafetyReport, TopicId};
use foxglove::messages::{
    FrameTransform, FrameTransforms, Pose, Quaternion, SceneEntity, SceneEntityDeletion, SceneUpdate, TextPrimitive,
    Vector3, scene_entity_deletion,
};

use crate::encode::{duration, protobuf, timestamp};
use crate::geometry::{box_cube, box_edges, cube, sphere, strip};
use crate::{AgentDiagnostics, AgentSafety, Diagnostics, Safety, SceneTopic, WORLD_FRAME, color};

/// How often the static scene (world, drones) is repeated, ns of log time, so a viewer that
/// seeks into the middle of a file finds it.
const STATIC_REPEAT_NS: u64 = 1_000_000_000;

/// One message of a Foxglove channel, ready to write.
#[derive(Debug, Clone, PartialEq)]
pub struct ViewMessage {
    /// Its channel.
    pub topic: SceneTopic,
    /// Log time, ns since the Unix epoch (the time of the raw message it derives from).
    pub log_time_ns: u64,
    /// Encoded bytes (protobuf or JSON, see [`SceneTopic::channel_spec`]).
    pub data: Vec<u8>,
}

/// What the view remembers of one best response until its cycle's plan arrives.
#[derive(Debug, Clone)]
struct Response {
    trajectory: Vec<[f64; 3]>,
    ess: f64,
    kl_bits: f64,
    compute_us: u32,
}

/// The Foxglove view of one run: feed it the raw payloads in log-time order
/// ([`observe`](Self::observe) or the typed methods), write what it returns.
///
/// Stateless about time except for the static-scene repeat and the best responses of cycles
/// whose plan has not arrived yet (bounded: cycles older than the newest plan are dropped).
#[derive(Debug, Clone)]
pub struct RunView {
    names: Vec<String>,
    /// The uncontrolled bodies' names (their `/tf` frames), config order.
    uncontrolled: Vec<String>,
    goals: Vec<[f64; 3]>,
    obstacles: Vec<Aabb>,
    bounds: Option<Aabb>,
    agent_size_m: f64,
    safety_distance_m: f64,
    budget_ms: f64,
    last_static_ns: Option<u64>,
    responses: BTreeMap<(u64, u32, u32), Response>,
    decode_errors: u64,
}

impl RunView {
    /// The view of `game` (agents, obstacles, bounds, sizes) with cycle budget `budget_ms`
    /// (0 for offline runs).
    pub fn new(game: &Game, budget_ms: f64) -> Self {
        let s = &game.scenario;
        Self {
            names: s.agents.iter().map(|a| a.name.clone()).collect(),
            uncontrolled: s.uncontrolled.iter().map(|b| b.name.clone()).collect(),
            goals: s.agents.iter().map(|a| [a.goal.x, a.goal.y, a.goal.z]).collect(),
            obstacles: s.obstacles.clone(),
            bounds: s.bounds,
            agent_size_m: s.agent_size_m,
            safety_distance_m: game.params.safety_distance_m,
            budget_ms,
            last_static_ns: None,
            responses: BTreeMap::new(),
            decode_errors: 0,
        }
    }

    /// Raw messages that could not be decoded (they are skipped).
    pub fn decode_errors(&self) -> u64 {
        self.decode_errors
    }

    /// The static scene, at the start of the file.
    pub fn start(&mut self, log_time_ns: u64) -> Vec<ViewMessage> {
        self.last_static_ns = Some(log_time_ns);
        vec![
            ViewMessage { topic: SceneTopic::World, log_time_ns, data: protobuf(&self.world(log_time_ns)) },
            ViewMessage { topic: SceneTopic::Drones, log_time_ns, data: protobuf(&self.drones(log_time_ns)) },
        ]
    }

    /// Postcard bytes of raw topic `topic` received at `log_time_ns` → Foxglove messages.
    pub fn observe(&mut self, topic: TopicId, bytes: &[u8], log_time_ns: u64) -> Vec<ViewMessage> {
        fn decode<T: serde::de::DeserializeOwned>(bytes: &[u8], errors: &mut u64) -> Option<T> {
            postcard::from_bytes(bytes).map_err(|_| *errors += 1).ok()
        }
        match topic {
            TopicId::MocapState => match decode::<MocapState>(bytes, &mut self.decode_errors) {
                Some(m) => self.mocap(&m, log_time_ns),
                None => Vec::new(),
            },
            TopicId::IbrStrategy => {
                if let Some(s) = decode::<IbrStrategy>(bytes, &mut self.decode_errors) {
                    self.strategy(&s);
                }
                Vec::new()
            }
            TopicId::Plan => match decode::<Plan>(bytes, &mut self.decode_errors) {
                Some(p) => self.plan(&p, log_time_ns),
                None => Vec::new(),
            },
            TopicId::BridgeSafety => match decode::<SafetyReport>(bytes, &mut self.decode_errors) {
                Some(r) => vec![self.safety(&r, log_time_ns)],
                None => Vec::new(),
            },
            _ => Vec::new(),
        }
    }

    /// `/tf` from a mocap frame (valid bodies only, uncontrolled bodies after the agents),
    /// plus the static scene once a second.
    pub fn mocap(&mut self, m: &MocapState, log_time_ns: u64) -> Vec<ViewMessage> {
        let mut out = self.repeat_static(log_time_ns);
        let n = m.agent_count().min(self.names.len());
        let frame = |name: &str, p: [f64; 3]| FrameTransform {
            timestamp: Some(timestamp(log_time_ns)),
            parent_frame_id: WORLD_FRAME.into(),
            child_frame_id: name.to_string(),
            translation: Some(Vector3 { x: p[0], y: p[1], z: p[2] }),
            rotation: Some(Quaternion { x: 0.0, y: 0.0, z: 0.0, w: 1.0 }),
        };
        let bodies = m.uncontrolled_count().min(self.uncontrolled.len());
        let transforms = (0..n)
            .filter(|&i| m.valid[i])
            .map(|i| frame(&self.names[i], m.position_m[i]))
            .chain(
                (0..bodies)
                    .filter(|&b| m.uncontrolled_valid[b])
                    .map(|b| frame(&self.uncontrolled[b], m.uncontrolled_position_m[b])),
            )
            .collect();
        out.push(ViewMessage { topic: SceneTopic::Tf, log_time_ns, data: protobuf(&FrameTransforms { transforms }) });
        out
    }

    /// Remembers a best response until its cycle's plan.
    pub fn strategy(&mut self, s: &IbrStrategy) {
        let h = s.horizon_steps();
        self.responses.insert(
            (s.header.cycle, s.agent, s.iteration),
            Response {
                trajectory: s.trajectory.points[..h].to_vec(),
                ess: s.ess,
                kl_bits: s.kl_bits,
                compute_us: s.compute_us,
            },
        );
    }

    /// `/scene/plan`, `/scene/ibr` and `/diagnostics` of the cycle `plan` commits.
    pub fn plan(&mut self, plan: &Plan, log_time_ns: u64) -> Vec<ViewMessage> {
        let mut out = self.repeat_static(log_time_ns);
        let cycle = plan.header.cycle;
        let n = plan.agent_count().min(self.names.len());
        let h = plan.horizon_steps();
        let stamp = Some(timestamp(log_time_ns));
        let path = |i: usize, points: &[[f64; 3]]| {
            std::iter::once(plan.position_m[i]).chain(points.iter().copied()).collect::<Vec<_>>()
        };
        let committed = (0..n)
            .map(|i| SceneEntity {
                timestamp: stamp,
                frame_id: WORLD_FRAME.into(),
                id: format!("plan/{}", self.names[i]),
                lines: vec![strip(path(i, &plan.trajectories[i].points[..h]), 3.0, color::agent(i, 1.0))],
                ..SceneEntity::default()
            })
            .collect();
        out.push(ViewMessage {
            topic: SceneTopic::Plan,
            log_time_ns,
            data: protobuf(&SceneUpdate { deletions: Vec::new(), entities: committed }),
        });

        let this_cycle: Vec<((u32, u32), Response)> = self
            .responses
            .range((cycle, 0, 0)..=(cycle, u32::MAX, u32::MAX))
            .map(|(&(_, a, it), r)| ((a, it), r.clone()))
            .collect();
        self.responses = self.responses.split_off(&(cycle + 1, 0, 0));
        let iterations = this_cycle.iter().map(|((_, it), _)| it + 1).max().unwrap_or(1).max(1);
        let predicted = this_cycle
            .iter()
            .filter(|((a, _), _)| (*a as usize) < n)
            .map(|((a, it), r)| {
                let a = *a as usize;
                let alpha = 0.15 + 0.6 * f64::from(it + 1) / f64::from(iterations);
                SceneEntity {
                    timestamp: stamp,
                    frame_id: WORLD_FRAME.into(),
                    id: format!("ibr/{}/{it}", self.names[a]),
                    lines: vec![strip(path(a, &r.trajectory), 1.0, color::agent(a, alpha))],
                    ..SceneEntity::default()
                }
            })
            .collect();
        out.push(ViewMessage {
            topic: SceneTopic::Ibr,
            log_time_ns,
            data: protobuf(&SceneUpdate {
                deletions: vec![SceneEntityDeletion {
                    timestamp: stamp,
                    r#type: scene_entity_deletion::Type::All as i32,
                    id: String::new(),
                }],
                entities: predicted,
            }),
        });

        let mut agents: Vec<AgentDiagnostics> = (0..n)
            .map(|i| AgentDiagnostics {
                id: i as u32,
                ess: f64::NAN,
                kl_bits: f64::NAN,
                compute_ms: f64::NAN,
                late_rounds: plan.late_rounds[i],
            })
            .collect();
        for ((a, _), r) in &this_cycle {
            // Iterations ascend within an agent: the last one wins.
            if let Some(d) = agents.get_mut(*a as usize) {
                d.ess = r.ess;
                d.kl_bits = r.kl_bits;
                d.compute_ms = f64::from(r.compute_us) / 1e3;
            }
        }
        let answered: Vec<(f64, f64)> =
            agents.iter().filter(|d| d.ess.is_finite()).map(|d| (d.ess, d.kl_bits)).collect();
        let count = answered.len().max(1) as f64;
        let ess_min =
            if answered.is_empty() { 0.0 } else { answered.iter().map(|a| a.0).fold(f64::INFINITY, f64::min) };
        let ess_mean = answered.iter().map(|a| a.0).sum::<f64>() / count;
        let kl_bits_mean = answered.iter().map(|a| a.1).sum::<f64>() / count;
        let mut min_separation_m = f64::INFINITY;
        for i in 0..n {
            for j in i + 1..n {
                let (p, q) = (plan.position_m[i], plan.position_m[j]);
                let d = ((p[0] - q[0]).powi(2) + (p[1] - q[1]).powi(2) + (p[2] - q[2]).powi(2)).sqrt();
                min_separation_m = min_separation_m.min(d);
            }
        }
        for d in &mut agents {
            // JSON has no NaN: an agent that did not answer this cycle shows 0.
            for x in [&mut d.ess, &mut d.kl_bits, &mut d.compute_ms] {
                if !x.is_finite() {
                    *x = 0.0;
                }
            }
        }
        let diagnostics = Diagnostics {
            cycle,
            cycle_ms: f64::from(plan.cycle_elapsed_us) / 1e3,
            budget_ms: self.budget_ms,
            ibr_iterations: plan.iterations,
            converged: u8::from(plan.stop_reason() == Ok(brswarm_msgs::StopReason::Converged)),
            deadline_misses: plan.late_rounds[..n].iter().map(|&l| u64::from(l)).sum(),
            min_separation_m: if min_separation_m.is_finite() { min_separation_m } else { 0.0 },
            ess_min: finite_or_zero(ess_min),
            ess_mean: finite_or_zero(ess_mean),
            kl_bits_mean: finite_or_zero(kl_bits_mean),
            agents,
        };
        out.push(ViewMessage {
            topic: SceneTopic::Diagnostics,
            log_time_ns,
            data: serde_json::to_vec(&diagnostics).unwrap_or_default(),
        });
        out
    }

    /// `/safety` from a bridge safety report: every drone of the view (slots past the
    /// report's agents show as flying, as the report's zero slots mean).
    pub fn safety(&self, r: &SafetyReport, log_time_ns: u64) -> ViewMessage {
        let agents = self
            .names
            .iter()
            .enumerate()
            .take(brswarm_msgs::MAX_AGENTS)
            .map(|(i, name)| AgentSafety {
                id: i as u32,
                name: name.clone(),
                state: r.state(i).map_or_else(|e| e.to_string(), |s| s.as_str().to_string()),
                state_code: r.states[i],
                reason: r.reason(i).map_or_else(|e| e.to_string(), |s| s.as_str().to_string()),
                changed: r.changed & (1 << i) != 0,
                landed: r.landed_mono_ns[i] != 0,
                separation_brakes: r.separation_brakes[i],
                battery_v: f64::from(r.battery_v[i]),
                status_age_ms: r.status_age_ms[i],
                rssi: r.rssi[i],
            })
            .collect();
        let safety = Safety { seq: r.seq, transitions: r.transitions, agents };
        ViewMessage { topic: SceneTopic::Safety, log_time_ns, data: serde_json::to_vec(&safety).unwrap_or_default() }
    }

    fn repeat_static(&mut self, log_time_ns: u64) -> Vec<ViewMessage> {
        match self.last_static_ns {
            Some(t) if log_time_ns.saturating_sub(t) < STATIC_REPEAT_NS => Vec::new(),
            _ => self.start(log_time_ns),
        }
    }

    fn world(&self, log_time_ns: u64) -> SceneUpdate {
        let stamp = Some(timestamp(log_time_ns));
        let mut entities = Vec::new();
        if let Some(b) = &self.bounds {
            entities.push(SceneEntity {
                timestamp: stamp,
                frame_id: WORLD_FRAME.into(),
                id: "workspace".into(),
                lifetime: Some(duration(0.0)),
                lines: vec![box_edges(b, 1.5, color::grey(0.6, 1.0))],
                ..SceneEntity::default()
            });
        }
        for (k, o) in self.obstacles.iter().enumerate() {
            entities.push(SceneEntity {
                timestamp: stamp,
                frame_id: WORLD_FRAME.into(),
                id: format!("obstacle/{k}"),
                cubes: vec![box_cube(o, color::grey(0.35, 0.6))],
                lines: vec![box_edges(o, 1.0, color::grey(0.2, 1.0))],
                ..SceneEntity::default()
            });
        }
        for (i, g) in self.goals.iter().enumerate() {
            entities.push(SceneEntity {
                timestamp: stamp,
                frame_id: WORLD_FRAME.into(),
                id: format!("goal/{}", self.names[i]),
                spheres: vec![sphere(*g, 0.08, color::agent(i, 0.8))],
                ..SceneEntity::default()
            });
        }
        SceneUpdate { deletions: Vec::new(), entities }
    }

    fn drones(&self, log_time_ns: u64) -> SceneUpdate {
        let stamp = Some(timestamp(log_time_ns));
        let s = self.agent_size_m;
        let entities = self
            .names
            .iter()
            .enumerate()
            .map(|(i, name)| SceneEntity {
                timestamp: stamp,
                frame_id: name.clone(),
                id: format!("drone/{name}"),
                frame_locked: true,
                cubes: vec![cube([0.0; 3], [s, s, s * 0.4], color::agent(i, 1.0))],
                spheres: vec![sphere([0.0; 3], self.safety_distance_m, color::agent(i, 0.12))],
                ..SceneEntity::default()
            })
            .chain(self.uncontrolled.iter().map(|name| SceneEntity {
                // an uncontrolled body: a hazard-yellow ball (agents are cubes), its
                // safety sphere and a label
                timestamp: stamp,
                frame_id: name.clone(),
                id: format!("uncontrolled/{name}"),
                frame_locked: true,
                spheres: vec![
                    sphere([0.0; 3], s, color::uncontrolled(1.0)),
                    sphere([0.0; 3], self.safety_distance_m, color::uncontrolled(0.15)),
                ],
                texts: vec![TextPrimitive {
                    pose: Some(Pose {
                        position: Some(Vector3 { x: 0.0, y: 0.0, z: s + 0.1 }),
                        orientation: Some(Quaternion { x: 0.0, y: 0.0, z: 0.0, w: 1.0 }),
                    }),
                    billboard: true,
                    font_size: 14.0,
                    scale_invariant: true,
                    color: Some(color::uncontrolled(1.0)),
                    text: format!("{name} (uncontrolled)"),
                }],
                ..SceneEntity::default()
            }))
            .collect();
        SceneUpdate { deletions: Vec::new(), entities }
    }
}

/// JSON has no NaN or ∞ (serde_json would write `null`, which the schema rejects).
fn finite_or_zero(x: f64) -> f64 {
    if x.is_finite() { x } else { 0.0 }
}

#[cfg(test)]
mod tests {
    use super::*;
    use brswarm_game::{GameParams, Scenario};
    use foxglove::messages::SceneUpdate;
    use prost::Message;

    fn view() -> RunView {
        let game = Game::new(Scenario::swap(3, 2.0, 0.5, 0.1, 100), GameParams::default()).expect("valid");
        RunView::new(&game, 90.0)
    }

    #[test]
    fn plan_after_strategies_shows_every_iteration_and_diagnostics() {
        let mut v = view();
        let mut plan = Plan { n_agents: 3, horizon: 4, iterations: 2, cycle_elapsed_us: 41_500, ..Plan::ZERO };
        plan.header.cycle = 7;
        plan.position_m[1] = [1.0, 0.0, 0.5];
        plan.late_rounds[2] = 1;
        for agent in 0..3 {
            for iteration in 0..2 {
                let mut s =
                    IbrStrategy { agent, iteration, horizon: 4, ess: 10.0 + f64::from(agent), ..IbrStrategy::ZERO };
                s.header.cycle = 7;
                s.kl_bits = f64::from(iteration);
                v.strategy(&s);
            }
        }
        let out = v.plan(&plan, 5_000_000_000);
        let ibr = out.iter().find(|m| m.topic == SceneTopic::Ibr).expect("ibr");
        let update = SceneUpdate::decode(ibr.data.as_slice()).expect("protobuf");
        assert_eq!(update.entities.len(), 6);
        assert!(update.entities.iter().all(|e| e.lines[0].points.len() == 5));
        let d: Diagnostics =
            serde_json::from_slice(&out.iter().find(|m| m.topic == SceneTopic::Diagnostics).expect("diagnostics").data)
                .expect("json");
        assert_eq!((d.cycle, d.ibr_iterations, d.deadline_misses), (7, 2, 1));
        assert_eq!(d.cycle_ms, 41.5);
        assert_eq!(d.ess_min, 10.0);
        assert_eq!(d.kl_bits_mean, 1.0);
        assert_eq!(d.min_separation_m, 0.0, "agents 0 and 2 are both at the origin");
        // The cycle's responses are consumed.
        let again = v.plan(&plan, 5_100_000_000);
        let update =
            SceneUpdate::decode(again.iter().find(|m| m.topic == SceneTopic::Ibr).expect("ibr").data.as_slice())
                .expect("protobuf");
        assert!(update.entities.is_empty());
    }

    #[test]
    fn mocap_gives_one_transform_per_valid_drone_and_repeats_the_static_scene() {
        let mut v = view();
        assert_eq!(v.start(0).len(), 2);
        let mut m = MocapState { n_agents: 3, ..MocapState::ZERO };
        m.valid = [true; brswarm_msgs::MAX_AGENTS];
        m.valid[1] = false;
        m.position_m[2] = [0.5, 0.25, 1.0];
        let out = v.mocap(&m, 10_000_000);
        assert_eq!(out.len(), 1, "no repeat within a second");
        let tf = FrameTransforms::decode(out[0].data.as_slice()).expect("protobuf");
        assert_eq!(tf.transforms.len(), 2);
        assert_eq!(tf.transforms[1].child_frame_id, "cf3");
        assert_eq!(tf.transforms[1].translation.as_ref().map(|t| t.y), Some(0.25));
        assert_eq!(v.mocap(&m, 1_500_000_000).len(), 3, "static scene again after a second");
    }

    #[test]
    fn an_uncontrolled_body_gets_its_frame_and_a_marked_entity() {
        let mut s = brswarm_game::Scenario::swap(2, 4.0, 0.3, 0.1, 100);
        s.uncontrolled.push(brswarm_game::UncontrolledSpec {
            name: "person".into(),
            model: Default::default(),
            candidate_goals_m: vec![],
            path: None,
        });
        let mut v = RunView::new(&Game::new(s, brswarm_game::GameParams::default()).expect("valid"), 0.0);
        let start = v.start(0);
        let drones = SceneUpdate::decode(start[1].data.as_slice()).expect("protobuf");
        let body = drones.entities.iter().find(|e| e.id == "uncontrolled/person").expect("the body's entity");
        assert_eq!((body.frame_id.as_str(), body.cubes.len(), body.spheres.len()), ("person", 0, 2));
        assert_eq!(body.texts[0].text, "person (uncontrolled)");
        let mut m = MocapState { n_agents: 2, n_uncontrolled: 1, ..MocapState::ZERO };
        m.uncontrolled_valid[0] = true;
        m.uncontrolled_position_m[0] = [1.0, -1.0, 0.3];
        let tf = FrameTransforms::decode(v.mocap(&m, 10)[0].data.as_slice()).expect("protobuf");
        assert_eq!(tf.transforms.len(), 1);
        assert_eq!(tf.transforms[0].child_frame_id, "person");
        m.uncontrolled_valid[0] = false;
        let tf = FrameTransforms::decode(v.mocap(&m, 20)[0].data.as_slice()).expect("protobuf");
        assert!(tf.transforms.is_empty(), "an unseen body has no frame");
    }

    #[test]
    fn a_safety_report_names_every_drone_with_its_state() {
        let v = view();
        let mut r = SafetyReport { n_agents: 3, seq: 9, ..SafetyReport::ZERO };
        r.set(1, brswarm_msgs::SafetyState::Hold, brswarm_msgs::SafetyReason::MocapStale, 5);
        r.set(2, brswarm_msgs::SafetyState::Landed, brswarm_msgs::SafetyReason::RunEnd, 7);
        let bytes = postcard::to_allocvec(&r).expect("encode");
        let mut v2 = v.clone();
        let out = v2.observe(TopicId::BridgeSafety, &bytes, 42);
        assert_eq!(out.len(), 1);
        assert_eq!((out[0].topic, out[0].log_time_ns), (SceneTopic::Safety, 42));
        let s: Safety = serde_json::from_slice(&out[0].data).expect("json");
        assert_eq!((s.seq, s.transitions, s.agents.len()), (9, 2, 3));
        let a = &s.agents[1];
        assert_eq!(
            (a.name.as_str(), a.state.as_str(), a.state_code, a.reason.as_str()),
            ("cf2", "hold", 1, "mocap-stale")
        );
        assert!(a.changed && !a.landed);
        assert_eq!((s.agents[2].state.as_str(), s.agents[2].landed), ("landed", true));
        assert_eq!((s.agents[0].state.as_str(), s.agents[0].changed), ("flying", false));
        let schema: serde_json::Value = serde_json::from_str(&crate::safety_schema()).expect("schema json");
        assert!(schema["properties"]["agents"].is_object());
    }

    #[test]
    fn garbage_bytes_are_counted_not_fatal() {
        let mut v = view();
        assert!(v.observe(TopicId::Plan, &[1, 2, 3], 0).is_empty());
        assert_eq!(v.decode_errors(), 1);
    }
}
