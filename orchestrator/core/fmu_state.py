"""An FMU instance's state calls, for rollback: the FMUs declare ``canGetAndSetFMUstate`` and
``canSerializeFMUstate`` (:class:`~orchestrator.core.fmu_backend.FmuInstance` has them from here)."""

from __future__ import annotations

from .errors import SimulationError


class FmuStateCalls:
    """``fmi2GetFMUstate`` and its kin on the FMPy instance ``_fmu`` of an FMU instance (with its
    ``name``, ``log`` and ``_failed``)."""

    # Each raises SimulationError, with the end of the FMU's log, if the FMU refuses the call.
    def get_state(self):
        """The instance's state now, an opaque FMI handle; release it with :meth:`free_state`."""
        return self._state_call("fmi2GetFMUstate", self._fmu.getFMUstate)

    def set_state(self, state) -> None:
        """Restore a state of :meth:`get_state` or :meth:`deserialize_state` (it stays valid)."""
        self._state_call("fmi2SetFMUstate", self._fmu.setFMUstate, state)

    def free_state(self, state) -> None:
        """Release a state; its handle must not be used again (pythonfmu leaves it set)."""
        self._state_call("fmi2FreeFMUstate", self._fmu.freeFMUstate, state)

    def serialize_state(self, state) -> bytes:
        """The state as bytes, to keep beyond the instance (a file, another process)."""
        return self._state_call("fmi2SerializeFMUstate", self._fmu.serializeFMUstate, state)

    def deserialize_state(self, data: bytes):
        """A new state handle from :meth:`serialize_state`'s bytes (of an instance of the same FMU)."""
        return self._state_call("fmi2DeSerializeFMUstate", self._fmu.deSerializeFMUstate, data)

    def _state_call(self, what: str, function, *args):
        from fmpy.fmi1 import FMICallException

        try:
            return function(*args)
        except FMICallException as e:
            self._failed(e.status)
            raise SimulationError(self.name, None, f"{what} failed", self.log[-10:]) from None

