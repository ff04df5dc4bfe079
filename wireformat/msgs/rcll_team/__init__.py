"""Generated protobuf modules of package rcll_team (see protos/generate.py)."""
