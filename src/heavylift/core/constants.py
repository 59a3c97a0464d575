"""Physical constants the controller's equations share."""

#: Standard gravity [m/s²] (the weight m·g of eqs. 5 and 8).
GRAVITY = 9.81
