# Writes examples/abb_irb6400{,_constrained}.toml (the long dynamics formulas are generated
# from the closed forms of docs/robots.md so both files stay identical). Run from the repo root.
al="((m2/3 + m3 + mp)*L2^2)"
be="((m3/3 + mp)*L3^2)"
ga="((m3/2 + mp)*L2*L3)"
M11=f"(J1 + {al}*cos(q2)^2 + 2*{ga}*cos(q2)*cos(q2 + q3) + {be}*cos(q2 + q3)^2)"
D2=f"(-({al}*sin(2*q2) + 2*{ga}*sin(2*q2 + q3) + {be}*sin(2*q2 + 2*q3)))"
D3=f"(-(2*{ga}*cos(q2)*sin(q2 + q3) + {be}*sin(2*q2 + 2*q3)))"
M22=f"({al} + {be} + 2*{ga}*cos(q3))"
M23=f"({be} + {ga}*cos(q3))"
M33=be
r2=f"(tau2 + {ga}*sin(q3)*(2*w2*w3 + w3^2) - g*((m2/2 + m3 + mp)*L2*cos(q2) + (m3/2 + mp)*L3*cos(q2 + q3)) + 0.5*{D2}*w1^2)"
r3=f"(tau3 - {ga}*sin(q3)*w2^2 - g*(m3/2 + mp)*L3*cos(q2 + q3) + 0.5*{D3}*w1^2)"
det=f"({al}*{be} - ({ga}*cos(q3))^2)"
w1=f"(tau1 - ({D2}*w2 + {D3}*w3)*w1) / {M11}"
w2=f"({M33}*{r2} - {M23}*{r3}) / {det}"
w3=f"({M22}*{r3} - {M23}*{r2}) / {det}"
def wrap(s):
    # break long formulas at ' + ' / ' - ' boundaries near 88 columns
    out=[];line=""
    for tok in s.split(" "):
        if len(line)+len(tok)+1>88 and tok in "+-*/" :
            out.append(line); line=tok
        else:
            line=(line+" "+tok) if line else tok
    out.append(line); return "\n".join(out)
def ml(s): return "'''\n"+wrap(s)+"\n'''"
def cfile(constrained):
    name="abb_irb6400_constrained" if constrained else "abb_irb6400"
    head=f'''# ABB IRB 6400/2.8, the three main axes (base yaw, shoulder, elbow), effort-optimal,
# rest to rest in 0.8 s{", joint speeds |w_i| <= 100 deg/s by FDA" if constrained else ", torque limits only (the speed limit is NOT imposed)"}.
# Paper: section 5.3 (Fig. 16). The paper's parameters (its ref. 24) are not available:
# this is a documented plausible model of a robot of that class; parameters, sources,
# the derivation by Lagrange and the measured results are in docs/robots.md.
#
# Model: joint 1 yaws the arm about the vertical axis (rotating base inertia J1);
# the shoulder (joint 2) sits on the yaw axis; upper arm = uniform rod L2, m2, elevation
# q2 above the horizontal; forearm = uniform rod L3, m3, at the relative elbow angle q3;
# payload mp a point mass at the wrist centre. Gravity acts on joints 2 and 3.
#   M11 = J1 + a cos^2 q2 + 2 k cos q2 cos(q2+q3) + b cos^2(q2+q3),  M12 = M13 = 0
#   M22 = a + b + 2 k cos q3,  M23 = b + k cos q3,  M33 = b
#   a = (m2/3 + m3 + mp) L2^2,  b = (m3/3 + mp) L3^2,  k = (m3/2 + mp) L2 L3
#   M11 w1' + (D2 w2 + D3 w3) w1 = tau1,   D_k = dM11/dq_k
#   [M22 M23; M23 M33] [w2'; w3'] = [tau2; tau3] - C - G + (1/2) [D2; D3] w1^2
#   C2 = -k sin q3 (2 w2 w3 + w3^2),  C3 = k sin q3 w2^2
#   G2 = g ((m2/2 + m3 + mp) L2 cos q2 + (m3/2 + mp) L3 cos(q2+q3)),  G3 = g (m3/2 + mp) L3 cos(q2+q3)
# (the format has no named subexpressions, so a, b, k are written out in the formulas.)
#
# Move (the paper's angles are garbled; docs/robots.md): in ABB's convention (axis 2 from
# the vertical, axis 3 the forearm's angle to the horizontal) from [-30, 15, 0] deg to
# [30, 0, 0] deg, i.e. q = (-30, 75, -75) deg -> (30, 90, -90) deg here: upper arm 15 deg
# forward of vertical to vertical, forearm horizontal throughout the ends.
# Controls: the torques normalized by their limits, u_i = tau_i / tau_imax, |u_i| <= 1
# (physical torques in N m reach thousands; unscaled, IPOPT needed 400-1000 iterations on
# the constrained problem instead of 14). Cost: int u1^2 + u2^2 + u3^2 dt
# = int sum (tau_i/tau_imax)^2 dt, so the three axes weigh alike.

[ocp]
name = "{name}"
description = "ABB IRB 6400-class arm, 3 main axes, effort-optimal rest to rest in 0.8 s{", |w_i| <= 100 deg/s by FDA" if constrained else ""} (paper sec. 5.3)"
t0 = 0.0
tf = 0.8

[constants]
J1 = 150.0       # inertia of the rotating base (frame, axis-2/3 motors) about the vertical axis, kg m^2
m2 = 200.0       # upper arm mass, kg
m3 = 180.0       # forearm mass incl. wrist, kg
mp = 120.0       # payload at the wrist centre, kg (IRB 6400/2.8-120 rating)
L2 = 1.1         # upper arm length (axis 2 to axis 3), m
L3 = 1.2         # forearm length (axis 3 to wrist centre), m
g = 9.81         # gravity, m/s^2
tau1max = 8000.0    # joint torque limits at the joint (motor torque x gear ratio), N m
tau2max = 12000.0
tau3max = 6000.0
wmax = 1.7453292519943295   # 100 deg/s in rad/s
q1a = -0.5235987755982988   # -30 deg: start of the base yaw, rad
q1b = 0.5235987755982988    # +30 deg: end of the base yaw, rad
q2a = 1.3089969389957472    # 75 deg: start elevation of the upper arm, rad
q2b = 1.5707963267948966    # 90 deg: end elevation (upper arm vertical), rad
q3a = -1.3089969389957472   # -75 deg: start elbow angle (forearm horizontal), rad
q3b = -1.5707963267948966   # -90 deg: end elbow angle (forearm horizontal), rad
'''
    if constrained:
        head+='''dt = 0.001       # FDA look-ahead step, s (physical time)
kappa0 = 0.1     # FDA offset at c = 0, rad/s (paper eq 67)
'''
    head+=f'''
[states]
q1 = {{ initial = "q1a", final = "q1b" }}   # base yaw, rad
q2 = {{ initial = "q2a", final = "q2b" }}   # shoulder: upper-arm elevation above horizontal, rad
q3 = {{ initial = "q3a", final = "q3b" }}   # elbow: forearm angle relative to the upper arm, rad
w1 = {{ initial = 0.0, final = 0.0 }}       # joint speeds, rad/s
w2 = {{ initial = 0.0, final = 0.0 }}
w3 = {{ initial = 0.0, final = 0.0 }}

[controls]
tau1 = {{ lower = "-tau1max", upper = "tau1max" }}   # joint torques, N m
tau2 = {{ lower = "-tau2max", upper = "tau2max" }}
tau3 = {{ lower = "-tau3max", upper = "tau3max" }}

[dynamics]
q1 = "w1"
q2 = "w2"
q3 = "w3"
# w1' = (tau1 - (D2 w2 + D3 w3) w1) / M11
w1 = {ml(w1)}
# w2' = (M33 r2 - M23 r3) / det,  r = tau - C - G + D w1^2 / 2
w2 = {ml(w2)}
# w3' = (M22 r3 - M23 r2) / det
w3 = {ml(w3)}

[cost]
running = "(tau1/tau1max)^2 + (tau2/tau2max)^2 + (tau3/tau3max)^2"
'''
    if constrained:
        for i in (1,2,3):
            head+=f'''
[[state_constraint]]
name = "speed{i}"
constraint = "-wmax <= w{i} <= wmax"   # |w{i}| <= 100 deg/s
method = "fda"
dt = "dt"
kappa = "kappa0*(1 - c)"
'''
    head+=f'''
# Homotopy (eq 16): at c = 0 the three axes are decoupled double integrators with the
# start configuration's inertias and no gravity, so with the quadratic cost the c = 0
# problem is linear-quadratic (solvable from a zero guess).
[homotopy]
[homotopy.aux.dynamics]
w1 = "tau1 / (J1 + {al}*cos(q2a)^2 + 2*{ga}*cos(q2a)*cos(q2a + q3a) + {be}*cos(q2a + q3a)^2)"
w2 = "tau2 / ({al} + {be} + 2*{ga}*cos(q3a))"
w3 = "tau3 / {be}"

[homotopy.schedules]
auto = [ {{ parameter = "c", from = 0.0, to = 1.0 }} ]
'''
    return head
import re
def normalize(s):
    s=s.replace('tau1 = {{ lower = "-tau1max", upper = "tau1max" }}   # joint torques, N m'.replace('{{','{').replace('}}','}'),
                'u1 = { lower = -1.0, upper = 1.0 }   # normalized joint torques: tau_i = tau_imax u_i')
    s=s.replace('tau2 = { lower = "-tau2max", upper = "tau2max" }','u2 = { lower = -1.0, upper = 1.0 }')
    s=s.replace('tau3 = { lower = "-tau3max", upper = "tau3max" }','u3 = { lower = -1.0, upper = 1.0 }')
    s=s.replace('running = "(tau1/tau1max)^2 + (tau2/tau2max)^2 + (tau3/tau3max)^2"','running = "u1^2 + u2^2 + u3^2"   # = sum (tau_i/tau_imax)^2')
    head,rest=s.split('[dynamics]')
    for i in '123':
        rest=re.sub(rf'\btau{i}\b(?!max)', f'tau{i}max*u{i}', rest)
    return head+'[dynamics]'+rest
open('examples/abb_irb6400.toml','w').write(normalize(cfile(False)))
open('examples/abb_irb6400_constrained.toml','w').write(normalize(cfile(True)))
