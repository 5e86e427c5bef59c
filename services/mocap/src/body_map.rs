//! Which mocap body is which agent: by name.

/// Maps a source's rigid bodies to agents by exact name (Crazyswarm2 uses the same rule:
/// the rigid body is named like the robot, e.g. `cf3`).
///
/// A body whose name no agent has is ignored; if two bodies share an agent's name the
/// first one counts. An agent without a body is never tracked (always stale).
///
/// # Example
/// ```
/// use brswarm_mocap::BodyMap;
/// let agents = ["cf1".to_string(), "cf2".to_string(), "cf3".to_string()];
/// let bodies = ["cf3".to_string(), "wand".to_string(), "cf1".to_string()];
/// let map = BodyMap::new(&agents, &bodies);
/// assert_eq!(map.agent_of(0), Some(2));
/// assert_eq!(map.agent_of(1), None);
/// assert_eq!(map.agent_of(2), Some(0));
/// assert_eq!(map.agents_without_body().collect::<Vec<_>>(), vec![1]);
/// ```
#[derive(Debug, Clone, PartialEq, Eq, Default)]
pub struct BodyMap {
    body_to_agent: Vec<Option<usize>>,
    agent_has_body: Vec<bool>,
}

impl BodyMap {
    /// The map between `agent_names` (scenario order) and `body_names` (source order).
    pub fn new(agent_names: &[String], body_names: &[String]) -> Self {
        let mut agent_has_body = vec![false; agent_names.len()];
        let body_to_agent = body_names
            .iter()
            .map(|body| {
                let agent = agent_names.iter().position(|a| a == body)?;
                if agent_has_body[agent] {
                    return None;
                }
                agent_has_body[agent] = true;
                Some(agent)
            })
            .collect();
        Self { body_to_agent, agent_has_body }
    }

    /// The agent of body `body`, if any.
    pub fn agent_of(&self, body: usize) -> Option<usize> {
        self.body_to_agent.get(body).copied().flatten()
    }

    /// Agents no body maps to.
    pub fn agents_without_body(&self) -> impl Iterator<Item = usize> + '_ {
        self.agent_has_body.iter().enumerate().filter(|(_, has)| !**has).map(|(i, _)| i)
    }

    /// Number of bodies the map knows.
    pub fn body_count(&self) -> usize {
        self.body_to_agent.len()
    }
}
