//! `ema fmu`: writes the FMI 3.0 FMU of the actuator (or of a model file's model) with the
//! given parameters as start values.

use crate::commands::{CliError, ParameterArgs};
use clap::Args;
use ema_fmi::model::FmuModel;
use ema_system::model_file::ModelFile;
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
    /// A model file (docs/models.md): the FMU of its model, its variables under the model's
    /// names (`left.rod_position`) and its parameters per instance (`right.prsm.clearance`),
    /// which `--set` and `--config` then take; without it, the reference EMA.
    #[arg(long, value_name = "FILE.toml")]
    model: Option<PathBuf>,
    #[command(flatten)]
    parameters: ParameterArgs,
}

/// Writes the FMU and says where.
pub fn fmu(args: &FmuArgs) -> Result<(), CliError> {
    let mut inputs = args.parameters.inputs();
    let model = match &args.model {
        None => FmuModel::reference(&args.parameters.load()?),
        Some(path) => {
            inputs.add("model file", path);
            let file = ModelFile::load(path)?;
            let mut settings = match &args.parameters.config {
                Some(config) => ModelFile::scoped_settings(config)?,
                None => Vec::new(),
            };
            settings.extend(args.parameters.settings.iter().cloned());
            let sets = ema_fmi::model::start_values(file.parameters(), &settings)?;
            FmuModel::from_file(&file, &sets)?
        }
    };
    let library = match &args.library {
        Some(path) => ema_fmi::archive::find_library(std::slice::from_ref(path))?,
        None => {
            let executable = std::env::current_exe()?;
            ema_fmi::archive::find_library(&ema_fmi::archive::library_candidates(&executable))?
        }
    };
    ema_fmi::archive::write_fmu(&args.out, &model, &library, &inputs)?;
    let of = match model.file() {
        Some(file) => format!(" of the model `{}`", file.name()),
        None => String::new(),
    };
    outln!(
        "wrote {}{of} (FMI 3.0, Model Exchange and Co-Simulation; binary from {})",
        args.out.display(),
        library.display()
    );
    Ok(())
}
