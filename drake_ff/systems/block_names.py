"""Blocks added flat into a caller's builder, kept under the names of one Diagram.

:class:`FlatBlocks` is the handle that the sampled servo's parts (the
encoder's sensing, the discrete compensator) return instead of a nested
Diagram.
"""

from __future__ import annotations

from pydrake.systems.framework import DiagramBuilder


class FlatBlocks:
    """Blocks added to a caller's DiagramBuilder, standing for one Diagram.

    A Diagram nested in another costs every continuous derivative evaluation
    of the loop its own context level (the manual's performance page has the
    measured cost): the sampled servo therefore adds its sensing and its
    compensator flat into one builder, and this handle keeps what callers
    used of the Diagram they replace, by the same names:
    ``HasInputPort``/``HasOutputPort``, ``GetOutputPort(name)``,
    ``GetSubsystemByName(name)`` (the named blocks) and ``get_name()``.
    An input may feed several blocks; :meth:`connect_input` and
    :meth:`export_input` wire all of them.
    """

    def __init__(self, name: str):
        self._name = name
        self._inputs: dict = {}
        self._outputs: dict = {}
        self._systems: dict = {}

    def get_name(self) -> str:
        return self._name

    def add(self, builder: DiagramBuilder, name: str, system):
        """``builder.AddNamedSystem`` that also records the block by name."""
        self._systems[name] = builder.AddNamedSystem(name, system)
        return self._systems[name]

    def take(self, name: str, port) -> None:
        """Declares that input ``name`` feeds the block input ``port``."""
        self._inputs.setdefault(name, []).append(port)

    def give(self, name: str, port) -> None:
        """Declares the block output ``port`` as output ``name``."""
        self._outputs[name] = port

    def HasInputPort(self, name: str) -> bool:
        return name in self._inputs

    def HasOutputPort(self, name: str) -> bool:
        return name in self._outputs

    def input_names(self) -> list:
        return list(self._inputs)

    def output_names(self) -> list:
        return list(self._outputs)

    def GetOutputPort(self, name: str):
        if name not in self._outputs:
            raise KeyError(
                f"{self._name} has no output '{name}'; allowed: {list(self._outputs)}"
            )
        return self._outputs[name]

    def GetSubsystemByName(self, name: str):
        if name not in self._systems:
            raise KeyError(
                f"{self._name} has no block '{name}'; allowed: {list(self._systems)}"
            )
        return self._systems[name]

    def connect_input(self, builder: DiagramBuilder, name: str, source) -> None:
        """Connects the output port ``source`` to every block input ``name`` feeds."""
        for port in self._inputs[name]:
            builder.Connect(source, port)

    def export_input(self, builder: DiagramBuilder, name: str, as_name=None) -> None:
        """Exports input ``name`` of the builder's Diagram (fanned out)."""
        first, *rest = self._inputs[name]
        index = builder.ExportInput(first, as_name or name)
        for port in rest:
            builder.ConnectInput(index, port)

    def export_all(self, builder: DiagramBuilder) -> None:
        """Exports every input and output under its own name."""
        for name in self._inputs:
            self.export_input(builder, name)
        for name, port in self._outputs.items():
            builder.ExportOutput(port, name)
