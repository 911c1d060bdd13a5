channels:
  thrust: "TTURT["
