controller:
  gains:
    lambda: &l [1, 1, 1, 1, 1, 1]
    a: *l
