"""USD in and out: stage, views and cameras, motion paths, targets, groups, instances, splines, sample
reads and writes, the retime entry point and TimingPass."""
