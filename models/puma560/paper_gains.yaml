# The paper's own gains: Tables 1 and 2 of "A State-Space Robust Feedforward
# Compensator for Industrial Robot Manipulators Needless to Computed Torque
# Control" (the paper in shared/paper/). K = [K1, K2, K3] (Table 1) and
# mu = [mu1, mu2, mu3, mu4] for p = 1, b1 = 0 (Table 2), as printed.
# k0 = K1 is the consistent reading of the tables (unit DC gain of the inner
# loop); the paper does not print k0.
#
# Joint 5's mu4 is printed as 10.5. Taken literally, the outer loop is stable
# only for an absurd back-emf constant (Kb + R Bm / Km > about 11 V s/rad);
# every other joint's mu4 is of order 1e-3 to 1e-2, and 0.0105 fits the pattern
# of joints 4 and 6 (0.0111, 0.0089). drake_ff therefore reads it as a misprint
# for 0.0105 (joint5_mu4_corrected) unless asked for the literal value.
joint5_mu4_printed: 10.5
joint5_mu4_corrected: 0.0105
K:
  - [87.111, -6.5389, -0.0597]
  - [159.781, -6.0157, -0.0376]
  - [81.505, -7.3243, -0.0557]
  - [2.3166, -3.8364, -0.1399]
  - [2.6325, -3.456, -0.159]
  - [2.6325, -3.223, -0.1588]
mu:
  - [2991.3, 66.2595, 0.522, 0.0015]
  - [2808.4, 52.5182, 0.346, 0.0008]
  - [2941.7, 65.7412, 0.5205, 0.0015]
  - [3300, 135.33, 2, 0.0111]
  - [2719.4, 117.7, 1.8, 10.5]
  - [1722.7, 82.6074, 1.4196, 0.0089]
