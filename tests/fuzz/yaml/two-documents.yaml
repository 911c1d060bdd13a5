loop:
  rate: 100
---
loop:
  rate: 200
