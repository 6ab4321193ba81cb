"""Errors the command line turns into one clear line and a non-zero exit."""


class SmassError(Exception):
    """Base class of every error smass-mj reports to a user without a traceback."""


class ScenarioError(SmassError, ValueError):
    """A scenario file or object is malformed; the message names file, field and reason."""


class PolicyError(SmassError, ValueError):
    """A checkpoint or policy cannot be loaded or does not fit the environment."""


class ConfigError(SmassError, ValueError):
    """A training configuration is malformed."""


class SimulationError(SmassError, RuntimeError):
    """A simulation became numerically unstable (MuJoCo reset it, or its state is not
    finite); the episode cannot go on. The message names the scenario, the env and why."""


class TrainingDiverged(SmassError, RuntimeError):
    """The policy's weights became NaN or infinite; the run stopped with its last finite
    checkpoint on disk."""


class Interrupted(SmassError):
    """A run stopped on a signal after saving what it had; ``signum`` is the signal
    (the command line exits with 128 + signum)."""

    def __init__(self, message: str, signum: int) -> None:
        super().__init__(message)
        self.signum = signum


class Terminated(KeyboardInterrupt):
    """SIGTERM during a command that has no state to save: raised where the signal lands,
    so the command's cleanup runs as for Ctrl-C (the command line exits 143)."""
