"""Generated protobuf modules of package llsf_log_msgs (see protos/generate.py)."""
