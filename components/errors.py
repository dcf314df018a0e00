"""The project's error base: every bad input ends here, naming what was wrong.

It lives in the lowest layer so that components, fmus and orchestrator derive their errors from the
one class (the command line reports a QuadloadError in one line, without a traceback). Most also
derive from the builtin they refine (ValueError, RuntimeError, ...), for callers that expect that.
"""


class QuadloadError(Exception):
    """Base of every error the project raises on purpose."""


class ParameterError(QuadloadError, ValueError):
    """A parameter value is outside what the model allows.

    `name` is the parameter as the user spells it (e.g. ``m_L`` or ``attach[2].r``).
    """

    def __init__(self, name: str, message: str):
        self.name = name
        super().__init__(f"parameter '{name}': {message}")


class NumericalError(QuadloadError, ArithmeticError):
    """The state left what the model can represent (NaN, Inf, off the manifold)."""
