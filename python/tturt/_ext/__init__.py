"""The compiled modules: `_core` (the dynamics, the switching controller, the simulator, the
parameter structs and their files), `_node` (the daemons' logic, in process) and `_bus` (the
live LCM bus). A package of their own, at the bottom of the layers: importing one imports
nothing of tturt's Python (the root re-exports them as tturt._core, tturt._node, tturt._bus)."""
