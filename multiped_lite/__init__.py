"""multiped-lite: logical-probabilistic adaptive control of a modular multiped robot."""
