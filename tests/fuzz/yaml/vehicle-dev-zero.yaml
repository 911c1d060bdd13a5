vehicle: /dev/zero
