//! `ema params`: the parameter set as commented TOML.

use crate::options::{CliError, ParameterArgs};
use clap::Args;

/// Options of `ema params`.
#[derive(Debug, Args)]
pub struct ParamsArgs {
    #[command(flatten)]
    parameters: ParameterArgs,
}

/// Prints the parameter set as commented TOML (every set of a model file, scoped).
pub fn params(args: &ParamsArgs) -> Result<(), CliError> {
    if args.parameters.model.is_some() {
        let design = args.parameters.design()?;
        out!("{}", design.parameters().to_commented_toml()?);
    } else {
        let parameters = args.parameters.load()?;
        out!("{}", parameters.to_commented_toml()?);
    }
    Ok(())
}
