//! The Foxglove channels: topics, schemas, encodings.

use brswarm_record::ChannelSpec;
use foxglove::Encode;
use foxglove::messages::{FrameTransforms, SceneUpdate};

use crate::{diagnostics_schema, safety_schema};

/// The fixed frame of every scene entity and the parent of every drone frame.
pub const WORLD_FRAME: &str = "world";
/// Workspace, obstacles and goals.
pub const WORLD_TOPIC: &str = "/scene/world";
/// The drones, as cubes of their collision size in their own frames.
pub const DRONES_TOPIC: &str = "/scene/drones";
/// `world` → drone transforms from mocap.
pub const TF_TOPIC: &str = "/tf";
/// The committed trajectories of the cycle.
pub const PLAN_TOPIC: &str = "/scene/plan";
/// The predicted trajectories of every IBR iteration of the cycle.
pub const IBR_TOPIC: &str = "/scene/ibr";
/// Plottable scalars per cycle ([`Diagnostics`](crate::Diagnostics)).
pub const DIAGNOSTICS_TOPIC: &str = "/diagnostics";
/// Every drone's safety state, per bridge report ([`Safety`](crate::Safety)).
pub const SAFETY_TOPIC: &str = "/safety";

/// One Foxglove channel of the view.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum SceneTopic {
    /// [`WORLD_TOPIC`].
    World,
    /// [`DRONES_TOPIC`].
    Drones,
    /// [`TF_TOPIC`].
    Tf,
    /// [`PLAN_TOPIC`].
    Plan,
    /// [`IBR_TOPIC`].
    Ibr,
    /// [`DIAGNOSTICS_TOPIC`].
    Diagnostics,
    /// [`SAFETY_TOPIC`].
    Safety,
}

impl SceneTopic {
    /// Every channel, in registration order.
    pub const ALL: [SceneTopic; 7] =
        [Self::World, Self::Drones, Self::Tf, Self::Plan, Self::Ibr, Self::Diagnostics, Self::Safety];

    /// The MCAP topic.
    pub fn topic(self) -> &'static str {
        match self {
            Self::World => WORLD_TOPIC,
            Self::Drones => DRONES_TOPIC,
            Self::Tf => TF_TOPIC,
            Self::Plan => PLAN_TOPIC,
            Self::Ibr => IBR_TOPIC,
            Self::Diagnostics => DIAGNOSTICS_TOPIC,
            Self::Safety => SAFETY_TOPIC,
        }
    }

    /// Position in [`ALL`](Self::ALL).
    pub fn index(self) -> usize {
        Self::ALL.iter().position(|t| *t == self).unwrap_or(0)
    }

    /// The channel to register: Foxglove's protobuf schema (binary `FileDescriptorSet`) or,
    /// for diagnostics and safety, a JSON Schema.
    pub fn channel_spec(self) -> ChannelSpec {
        let spec = match self {
            Self::Tf => protobuf::<FrameTransforms>(self.topic()),
            Self::Diagnostics => ChannelSpec::foreign(
                self.topic(),
                "brswarm.Diagnostics",
                "jsonschema",
                diagnostics_schema().as_bytes(),
                "json",
            ),
            Self::Safety => {
                ChannelSpec::foreign(self.topic(), "brswarm.Safety", "jsonschema", safety_schema().as_bytes(), "json")
            }
            _ => protobuf::<SceneUpdate>(self.topic()),
        };
        spec.with_metadata("derived", "true").with_metadata("viewer", "foxglove")
    }
}

fn protobuf<T: Encode>(topic: &str) -> ChannelSpec {
    match T::get_schema() {
        Some(schema) => {
            ChannelSpec::foreign(topic, &schema.name, &schema.encoding, &schema.data, &T::get_message_encoding())
        }
        None => ChannelSpec::foreign(topic, "", "", &[], &T::get_message_encoding()),
    }
}

/// The specs of every Foxglove channel, in [`SceneTopic::ALL`] order.
pub fn channel_specs() -> Vec<ChannelSpec> {
    SceneTopic::ALL.iter().map(|t| t.channel_spec()).collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn scene_channels_use_foxglove_schema_names() {
        let specs = channel_specs();
        assert_eq!(specs[0].schema_name, "foxglove.SceneUpdate");
        assert_eq!(specs[0].schema_encoding, "protobuf");
        assert_eq!(specs[0].message_encoding, "protobuf");
        assert!(!specs[0].schema_data.is_empty());
        assert_eq!(specs[SceneTopic::Tf.index()].schema_name, "foxglove.FrameTransforms");
        assert_eq!(specs[SceneTopic::Diagnostics.index()].message_encoding, "json");
        assert_eq!(specs[SceneTopic::Safety.index()].schema_name, "brswarm.Safety");
        assert_eq!(specs[SceneTopic::Safety.index()].schema_encoding, "jsonschema");
    }
}
