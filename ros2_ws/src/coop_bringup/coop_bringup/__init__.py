"""coop_bringup: running the suite (the demo pipeline, ``make up``, the launch file)."""
