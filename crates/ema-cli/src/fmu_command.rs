//! `ema fmu`: writes the FMI 3.0 FMU of the actuator with the given parameters as start values.

use crate::options::{CliError, ParameterArgs};
use clap::Args;
use std::path::PathBuf;

/// Options of `ema fmu`.
#[derive(Debug, Args)]
pub struct FmuArgs {
    /// The FMU to write.
    #[arg(long, value_name = "FILE.fmu", default_value = "ema.fmu")]
    out: PathBuf,
    /// The FMU's shared library (`libema_fmi.so`, from `cargo build --release -p ema-fmi`);
    /// by default the one beside the `ema` executable.
    #[arg(long, value_name = "FILE.so")]
    library: Option<PathBuf>,
    #[command(flatten)]
    parameters: ParameterArgs,
}

/// Writes the FMU and says where.
pub fn fmu(args: &FmuArgs) -> Result<(), CliError> {
    let parameters = args.parameters.load()?;
    let library = match &args.library {
        Some(path) => ema_fmi::archive::find_library(std::slice::from_ref(path))?,
        None => {
            let executable = std::env::current_exe()?;
            ema_fmi::archive::find_library(&ema_fmi::archive::library_candidates(&executable))?
        }
    };
    let inputs = args.parameters.inputs();
    ema_fmi::archive::write_fmu(&args.out, &parameters, &library, &inputs)?;
    outln!(
        "wrote {} (FMI 3.0, Model Exchange and Co-Simulation; binary from {})",
        args.out.display(),
        library.display()
    );
    Ok(())
}
