"""Exception types of tpjb-rig: each says what went wrong, and where."""


class TpjbRigError(Exception):
    """Base class of every error raised on purpose by tpjb-rig."""


class ConfigError(TpjbRigError, ValueError):
    """A configuration key has a bad value; the message names the key, the value and the allowed range."""

    def __init__(self, key: str, value, allowed: str):
        self.key, self.value, self.allowed = key, value, allowed
        super().__init__(f"config key '{key}' = {value!r}: {allowed}")


class IntegrationDiverged(TpjbRigError, RuntimeError):
    """The time integration left the model's validity (NaN, film collapse, step underflow)."""

    def __init__(self, reason: str, t: float, speed_rpm: float, state=None):
        self.reason, self.t, self.speed_rpm, self.state = reason, t, speed_rpm, state
        msg = f"integration diverged at t = {t:.6g} s, speed = {speed_rpm:.6g} rpm: {reason}"
        if state is not None:
            msg += f"\nstate = {list(map(float, state))}"
        super().__init__(msg)


class SolverError(TpjbRigError, RuntimeError):
    """A steady solver (equilibrium, THD, Reynolds) failed to converge."""


class InterfaceMissing(TpjbRigError, ImportError):
    """A ROS 2 interface package (e.g. tpjb_rig_msgs) does not import: not built or not on the path."""


class RecordingError(TpjbRigError, ValueError):
    """A recording (MCAP) lacks a topic or field that the command needs; the message names it."""


class ViewerError(TpjbRigError, RuntimeError):
    """A rerun viewer or server could not be started or reached."""


class ShootingNotConverged(TpjbRigError, RuntimeError):
    """Newton shooting for a periodic orbit did not converge; residual_history holds the weighted residual
    max_i |x_i(nT) - x_i(0)| / atol_i of every Newton iterate (NaN: a rejected last step)."""

    def __init__(self, reason: str, residual_history, iterations: int):
        self.reason, self.residual_history, self.iterations = reason, list(residual_history), int(iterations)
        hist = ", ".join(f"{r:.3g}" for r in self.residual_history)
        super().__init__(f"shooting did not converge after {iterations} Newton steps: {reason}; "
                         f"residual history [{hist}]")


class MalformedMessage(TpjbRigError, ValueError):
    """An incoming message breaks its contract (docs/INTERFACES.md); it is dropped, never processed.

    `type_name` is the message type (e.g. "ProbeBlock"), `field` the offending field, `reason` what is wrong and
    `kind` a short fixed category of it (non-finite, out-of-range, length-mismatch, too-long, empty, unknown-name,
    bad-stamp, non-monotonic, ahead-of-clock): drop counters are keyed by field and kind, so they stay bounded.
    """

    def __init__(self, type_name: str, field: str, reason: str, kind: str = "invalid"):
        self.type_name, self.field, self.reason, self.kind = type_name, field, reason, kind
        super().__init__(f"{type_name}.{field}: {reason}")
