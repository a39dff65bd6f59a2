"""The Drake side: the plant, its sensing, and the two shells that run the
controller's core blocks (adapter.BlockSystem, one LeafSystem per block;
fused.FusedController, all blocks in one system), wired by diagram.py."""
