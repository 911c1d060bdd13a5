limits:
  state_timeout: 100
