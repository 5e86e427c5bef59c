//! The command line of a service binary: the common [`ServiceArgs`] and the service's own.

use clap::{Args, CommandFactory, FromArgMatches, Parser};

use crate::ServiceArgs;

/// `--run-id ID --config FILE [--set KEY=VALUE]...` plus the service's own arguments `X`
/// (none by default), parsed under the binary's name.
///
/// # Example
/// ```
/// use brswarm_service::{NoArgs, ServiceCli};
/// let cli = ServiceCli::<NoArgs>::try_parse_as(
///     "brswarm-mocap",
///     "Publishes the tracked poses",
///     ["brswarm-mocap", "--run-id", "r1", "--config", "run.toml", "--set", "mocap.source=sim"],
/// )
/// .unwrap();
/// assert_eq!((cli.service.run_id.as_str(), cli.service.set.len()), ("r1", 1));
/// let err = ServiceCli::<NoArgs>::try_parse_as("brswarm-mocap", "", ["brswarm-mocap"]).unwrap_err();
/// assert!(err.to_string().contains("--run-id"));
/// ```
#[derive(Debug, Clone, PartialEq, Eq, Parser)]
pub struct ServiceCli<X: Args = NoArgs> {
    /// Run id, config and overrides.
    #[command(flatten)]
    pub service: ServiceArgs,
    /// The service's own arguments.
    #[command(flatten)]
    pub extra: X,
}

/// No arguments beyond [`ServiceArgs`].
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Args)]
pub struct NoArgs {}

impl<X: Args> ServiceCli<X> {
    /// Parses the process's arguments as binary `name` (`about` for `--help`, which then
    /// lists the arguments: the rustdoc of this type is not help text); prints the usage
    /// error and exits 2 on bad arguments, as clap does.
    pub fn parse_as(name: &'static str, about: &'static str) -> Self {
        Self::try_parse_as(name, about, std::env::args_os()).unwrap_or_else(|e| e.exit())
    }

    /// [`parse_as`](Self::parse_as) over `args` (the first is the program), returning
    /// clap's error.
    pub fn try_parse_as<I, T>(name: &'static str, about: &'static str, args: I) -> Result<Self, clap::Error>
    where
        I: IntoIterator<Item = T>,
        T: Into<std::ffi::OsString> + Clone,
    {
        // clap's derive takes `long_about` from this type's rustdoc (its example included):
        // `about` alone is the help's text.
        let mut command =
            Self::command().name(name).bin_name(name).about(about).long_about(None).version(env!("CARGO_PKG_VERSION"));
        let matches = command.try_get_matches_from_mut(args)?;
        Self::from_arg_matches(&matches).map_err(|e| e.format(&mut command))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[derive(Debug, Clone, PartialEq, Eq, Args)]
    struct Extra {
        /// Stand by beside the bridge.
        #[arg(long)]
        standby: bool,
    }

    #[test]
    fn help_reads_as_help() {
        for flag in ["--help", "-h"] {
            let e = ServiceCli::<Extra>::try_parse_as("brswarm-bridge", "Streams the plans", ["brswarm-bridge", flag])
                .unwrap_err();
            assert_eq!(e.kind(), clap::error::ErrorKind::DisplayHelp);
            let help = e.to_string();
            assert!(help.starts_with("Streams the plans"), "{help}");
            for rustdoc in ["# Example", "```", "use brswarm_service", "ServiceArgs"] {
                assert!(!help.contains(rustdoc), "{flag} shows rustdoc ({rustdoc:?}):\n{help}");
            }
            for arg in ["--run-id", "--config", "--set", "--standby", "Stand by beside the bridge"] {
                assert!(help.contains(arg), "{flag} lacks {arg}:\n{help}");
            }
        }
    }
}
