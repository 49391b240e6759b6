//! `ema fmu`: writes the FMI 3.0 or 2.0 FMU of the actuator (or of a model file's model) with
//! the given parameters as start values.

use crate::options::{CliError, ParameterArgs};
use clap::Args;
use ema_fmi::description::FmiVersion;
use ema_fmi::model::FmuModel;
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
    /// The FMI version of the FMU: `3` (FMI 3.0) or `2` (FMI 2.0); both with Model Exchange
    /// and Co-Simulation, from the same library.
    #[arg(long, value_name = "2|3", default_value = "3")]
    fmi_version: String,
    // With --model, the FMU of the model file: its variables under the model's names
    // (`left.rod_position`), its parameters per instance (`right.prsm.clearance`), whose start
    // values --config and --set give; without it, the reference EMA.
    #[command(flatten)]
    parameters: ParameterArgs,
}

/// Writes the FMU and says where.
pub fn fmu(args: &FmuArgs) -> Result<(), CliError> {
    let version = FmiVersion::parse("--fmi-version", &args.fmi_version)?;
    let inputs = args.parameters.inputs();
    let model = match args.parameters.model_file()? {
        None => FmuModel::reference(&args.parameters.load()?),
        Some((file, sets)) => FmuModel::from_file(&file, &sets)?,
    };
    let library = match &args.library {
        Some(path) => ema_fmi::archive::find_library(std::slice::from_ref(path))?,
        None => {
            let executable = std::env::current_exe()?;
            ema_fmi::archive::find_library(&ema_fmi::archive::library_candidates(&executable))?
        }
    };
    ema_fmi::archive::write_fmu(&args.out, &model, &library, &inputs, version)?;
    let of = match model.file() {
        Some(file) => format!(" of the model `{}`", file.name()),
        None => String::new(),
    };
    outln!(
        "wrote {}{of} (FMI {}, Model Exchange and Co-Simulation; binary from {})",
        args.out.display(),
        version.attribute(),
        library.display()
    );
    Ok(())
}
