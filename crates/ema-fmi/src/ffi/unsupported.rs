//! The functions of the standards this FMU does not provide (Scheduled Execution, clocks, FMU
//! state, derivatives, dependencies, configuration, asynchronous steps): each logs why and
//! returns `fmi3Error` (`fmi2Error`, the same value).

use super::registry::{Instance3, Status, ValueReference, with_component};
use crate::error::FmuError;
use std::ffi::{c_char, c_int, c_void};

/// Functions the FMU does not provide: they log why and return `fmi3Error`.
macro_rules! unsupported {
    ($($name:ident($($arg:ident: $t:ty),*) => $reason:expr;)*) => {$(
        #[unsafe(no_mangle)]
        /// Not provided by this FMU: logs why and returns `fmi3Error` (`fmi2Error`).
        pub extern "C" fn $name(instance: Instance3, $($arg: $t),*) -> Status {
            $(let _ = $arg;)*
            with_component(instance, stringify!($name), |_| {
                Err(FmuError::Unsupported { function: stringify!($name), reason: $reason })
            })
        }
    )*};
}

const NO_FMU_STATE: &str = "canGetAndSetFMUState=\"false\": restart the instance instead";
const NO_CLOCKS: &str = "the model has no clocks";
const NO_DEPENDENCIES: &str = "the model description lists no dependencies: every output \
                               depends on every state and input";

unsupported! {
    fmi3GetNumberOfVariableDependencies(_vr: ValueReference, _n: *mut usize)
        => NO_DEPENDENCIES;
    fmi3GetVariableDependencies(_dependent: ValueReference, _element_indices: *mut usize,
        _independents: *mut ValueReference, _independent_indices: *mut usize,
        _kinds: *mut c_int, _n: usize) => NO_DEPENDENCIES;
    fmi3GetFMUState(_state: *mut *mut c_void) => NO_FMU_STATE;
    fmi3SetFMUState(_state: *mut c_void) => NO_FMU_STATE;
    fmi3FreeFMUState(_state: *mut *mut c_void) => NO_FMU_STATE;
    fmi3SerializedFMUStateSize(_state: *mut c_void, _size: *mut usize) => NO_FMU_STATE;
    fmi3SerializeFMUState(_state: *mut c_void, _bytes: *mut u8, _size: usize) => NO_FMU_STATE;
    fmi3DeserializeFMUState(_bytes: *const u8, _size: usize, _state: *mut *mut c_void)
        => NO_FMU_STATE;
    fmi3GetDirectionalDerivative(_unknowns: *const ValueReference, _n_unknowns: usize,
        _knowns: *const ValueReference, _n_knowns: usize, _seed: *const f64, _n_seed: usize,
        _sensitivity: *mut f64, _n_sensitivity: usize)
        => "providesDirectionalDerivatives=\"false\"";
    fmi3GetAdjointDerivative(_unknowns: *const ValueReference, _n_unknowns: usize,
        _knowns: *const ValueReference, _n_knowns: usize, _seed: *const f64, _n_seed: usize,
        _sensitivity: *mut f64, _n_sensitivity: usize)
        => "providesAdjointDerivatives=\"false\"";
    fmi3EnterConfigurationMode() => "the model has no structural parameters";
    fmi3ExitConfigurationMode() => "the model has no structural parameters";
    fmi3GetIntervalDecimal(_vrs: *const ValueReference, _n: usize, _intervals: *mut f64,
        _qualifiers: *mut c_int) => NO_CLOCKS;
    fmi3GetIntervalFraction(_vrs: *const ValueReference, _n: usize, _counters: *mut u64,
        _resolutions: *mut u64, _qualifiers: *mut c_int) => NO_CLOCKS;
    fmi3GetShiftDecimal(_vrs: *const ValueReference, _n: usize, _shifts: *mut f64)
        => NO_CLOCKS;
    fmi3GetShiftFraction(_vrs: *const ValueReference, _n: usize, _counters: *mut u64,
        _resolutions: *mut u64) => NO_CLOCKS;
    fmi3SetIntervalDecimal(_vrs: *const ValueReference, _n: usize, _intervals: *const f64)
        => NO_CLOCKS;
    fmi3SetIntervalFraction(_vrs: *const ValueReference, _n: usize, _counters: *const u64,
        _resolutions: *const u64) => NO_CLOCKS;
    fmi3SetShiftDecimal(_vrs: *const ValueReference, _n: usize, _shifts: *const f64)
        => NO_CLOCKS;
    fmi3SetShiftFraction(_vrs: *const ValueReference, _n: usize, _counters: *const u64,
        _resolutions: *const u64) => NO_CLOCKS;
    fmi3EvaluateDiscreteStates() => "the model has no discrete states";
    fmi3GetOutputDerivatives(_vrs: *const ValueReference, _n: usize, _orders: *const i32,
        _values: *mut f64, _n_values: usize) => "maxOutputDerivativeOrder is 0";
    fmi3ActivateModelPartition(_clock: ValueReference, _time: f64)
        => "this FMU provides Model Exchange and Co-Simulation only";
}

const NO_FMU_STATE_2: &str = "canGetAndSetFMUstate=\"false\": restart the instance instead";
const NO_STATUS: &str = "fmi2DoStep always finishes its step before it returns (no fmi2Pending)";

unsupported! {
    fmi2GetFMUstate(_state: *mut *mut c_void) => NO_FMU_STATE_2;
    fmi2SetFMUstate(_state: *mut c_void) => NO_FMU_STATE_2;
    fmi2FreeFMUstate(_state: *mut *mut c_void) => NO_FMU_STATE_2;
    fmi2SerializedFMUstateSize(_state: *mut c_void, _size: *mut usize) => NO_FMU_STATE_2;
    fmi2SerializeFMUstate(_state: *mut c_void, _bytes: *mut c_char, _size: usize)
        => NO_FMU_STATE_2;
    fmi2DeSerializeFMUstate(_bytes: *const c_char, _size: usize, _state: *mut *mut c_void)
        => NO_FMU_STATE_2;
    fmi2GetDirectionalDerivative(_unknowns: *const ValueReference, _n_unknowns: usize,
        _knowns: *const ValueReference, _n_knowns: usize, _seed: *const f64,
        _sensitivity: *mut f64) => "providesDirectionalDerivative=\"false\"";
    fmi2SetRealInputDerivatives(_vr: *const ValueReference, _nvr: usize, _order: *const c_int,
        _value: *const f64) => "canInterpolateInputs=\"false\": inputs are held over a step";
    fmi2GetRealOutputDerivatives(_vr: *const ValueReference, _nvr: usize,
        _order: *const c_int, _value: *mut f64) => "maxOutputDerivativeOrder is 0";
    fmi2CancelStep() => NO_STATUS;
    fmi2GetStatus(_kind: c_int, _value: *mut c_int) => NO_STATUS;
    fmi2GetRealStatus(_kind: c_int, _value: *mut f64) => NO_STATUS;
    fmi2GetIntegerStatus(_kind: c_int, _value: *mut c_int) => NO_STATUS;
    fmi2GetBooleanStatus(_kind: c_int, _value: *mut c_int) => NO_STATUS;
    fmi2GetStringStatus(_kind: c_int, _value: *mut *const c_char) => NO_STATUS;
}
