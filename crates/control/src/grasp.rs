//! grasp (in progress)
