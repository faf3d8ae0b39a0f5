"""coop_study: many transfers as one job (capability maps), on a local
process pool or a Ray cluster; results in Parquet (no rclpy except the
optional planning-node client)."""
