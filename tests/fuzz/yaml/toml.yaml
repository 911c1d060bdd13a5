[loop]
rate = 100
