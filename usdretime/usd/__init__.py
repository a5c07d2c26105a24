"""USD in and out: stage, views and cameras, motion paths, targets, groups, instances, splines, and sample
reads and writes. The retime entry point and TimingPass build on these in ``usdretime.passes``."""
