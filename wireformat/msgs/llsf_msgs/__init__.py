"""Generated protobuf modules of package llsf_msgs (see protos/generate.py)."""
