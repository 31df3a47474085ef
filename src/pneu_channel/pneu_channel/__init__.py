"""Channel node: the network between master and slave, with configurable delay, jitter and loss."""
