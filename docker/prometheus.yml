# Prometheus scrape configuration for docker/compose.yaml (profile
# "monitoring"): rotsyncd's metrics (rotsync_*) every 5 s.
global:
  scrape_interval: 5s
scrape_configs:
  - job_name: rotsyncd
    static_configs:
      - targets: ["rotsyncd:9464"]
