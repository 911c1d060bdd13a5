channels:
  state: "TTURT\0STATE"
