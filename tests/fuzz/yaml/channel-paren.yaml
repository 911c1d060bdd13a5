channels:
  state: "TTURT("
