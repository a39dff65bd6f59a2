"""The controller's core: the paper's rules as plain Python objects.

Nothing here imports Drake. Each block (core.block.Block) has named inputs,
named outputs, a named memory layout and a ``step``; the shells in
runner_drake.systems run the same objects, one LeafSystem per block
(``simulation.implementation: diagram``) or all in one discrete system
(``fused``).
"""
