"""Generated protobuf modules of package rcll_sim (see protos/generate.py)."""
