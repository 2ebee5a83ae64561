# Symbolic check (sympy) of the robot models of docs/robots.md: the equations of motion
# derived by Lagrange from the kinetic energy of the rods / point masses (and gravity)
# agree with the closed forms written in examples/two_link_tocp*.toml and
# examples/abb_irb6400*.toml. Run: python3 bench/robots_lagrange_check.py (prints zeros).
import sympy as sp
t=sp.symbols('t')
# ---- ABB 3-axis: Lagrange from the kinetic energy of rods + point payload
J1,m2,m3,mp,L2,L3,g=sp.symbols('J1 m2 m3 mp L2 L3 g',positive=True)
q=[sp.Function(f'q{i}')(t) for i in (1,2,3)]
s=sp.symbols('s')
def pos(r,z):  # cylindrical -> cartesian, yaw q1
    return sp.Matrix([r*sp.cos(q[0]), r*sp.sin(q[0]), z])
c2,s2=sp.cos(q[1]),sp.sin(q[1]); c23,s23=sp.cos(q[1]+q[2]),sp.sin(q[1]+q[2])
p_up=pos(s*L2*c2, s*L2*s2)              # s in [0,1]
p_fo=pos(L2*c2+s*L3*c23, L2*s2+s*L3*s23)
p_tip=p_fo.subs(s,1)
v=lambda p: p.diff(t)
T=sp.Rational(1,2)*J1*q[0].diff(t)**2
T+=sp.integrate(sp.Rational(1,2)*m2*(v(p_up).dot(v(p_up))),(s,0,1))
T+=sp.integrate(sp.Rational(1,2)*m3*(v(p_fo).dot(v(p_fo))),(s,0,1))
T+=sp.Rational(1,2)*mp*v(p_tip).dot(v(p_tip))
V=g*(sp.integrate(m2*p_up[2],(s,0,1))+sp.integrate(m3*p_fo[2],(s,0,1))+mp*p_tip[2])
Lag=T-V
tau=[sp.simplify(sp.diff(Lag.diff(qi.diff(t)),t)-Lag.diff(qi)) for qi in q]
# my formulas
Q1,Q2,Q3,W1,W2,W3,A1,A2,A3=sp.symbols('Q1 Q2 Q3 W1 W2 W3 A1 A2 A3')
sub={}
for i,(Q,W,A) in enumerate(zip((Q1,Q2,Q3),(W1,W2,W3),(A1,A2,A3))):
    sub[q[i].diff(t,2)]=A; sub[q[i].diff(t)]=W; sub[q[i]]=Q
tau=[sp.expand(sp.simplify(x.subs(sub))) for x in tau]
al=(m2/3+m3+mp)*L2**2; be=(m3/3+mp)*L3**2; ga=(m3/2+mp)*L2*L3
C2,S2,C23,S23=sp.cos(Q2),sp.sin(Q2),sp.cos(Q2+Q3),sp.sin(Q2+Q3)
M11=J1+al*C2**2+2*ga*C2*C23+be*C23**2
D2=-(al*sp.sin(2*Q2)+2*ga*sp.sin(2*Q2+Q3)+be*sp.sin(2*Q2+2*Q3))
D3=-(2*ga*C2*S23+be*sp.sin(2*Q2+2*Q3))
M22=al+be+2*ga*sp.cos(Q3); M23=be+ga*sp.cos(Q3); M33=be
Cc2=-ga*sp.sin(Q3)*(2*W2*W3+W3**2); Cc3=ga*sp.sin(Q3)*W2**2
G2=g*((m2/2+m3+mp)*L2*C2+(m3/2+mp)*L3*C23); G3=g*(m3/2+mp)*L3*C23
mine=[M11*A1+(D2*W2+D3*W3)*W1,
      M22*A2+M23*A3+Cc2+G2-D2*W1**2/2,
      M23*A2+M33*A3+Cc3+G3-D3*W1**2/2]
import random
for k in range(3):
    d=tau[k]-mine[k]
    vals={x:random.uniform(-2,2) for x in (Q1,Q2,Q3,W1,W2,W3,A1,A2,A3)}
    vals.update({J1:150,m2:200,m3:180,mp:120,L2:1.1,L3:1.2,g:9.81})
    print('ABB tau',k+1,'diff',[float(d.subs({**vals,**{x:random.uniform(-2,2) for x in (Q1,Q2,Q3,W1,W2,W3,A1,A2,A3)}})) for _ in range(3)])
# ---- two-link planar with point payload, COM mid-link
m1,l1,l2,I1,I2=sp.symbols('m1 l1 l2 I1 I2',positive=True)
th=[sp.Function(f'th{i}')(t) for i in (1,2)]
def P(x,y): return sp.Matrix([x,y])
pc1=P(l1/2*sp.cos(th[0]),l1/2*sp.sin(th[0]))
pe=P(l1*sp.cos(th[0]),l1*sp.sin(th[0]))
pc2=pe+P(l2/2*sp.cos(th[0]+th[1]),l2/2*sp.sin(th[0]+th[1]))
ptip=pe+P(l2*sp.cos(th[0]+th[1]),l2*sp.sin(th[0]+th[1]))
w1=th[0].diff(t); w12=w1+th[1].diff(t)
T=sp.Rational(1,2)*(m1*v(pc1).dot(v(pc1))+I1*w1**2+m2*v(pc2).dot(v(pc2))+I2*w12**2+mp*v(ptip).dot(v(ptip)))
u=[sp.simplify(sp.diff(T.diff(x.diff(t)),t)-T.diff(x)) for x in th]
sub={th[0].diff(t,2):A1,th[1].diff(t,2):A2,th[0].diff(t):W1,th[1].diff(t):W2,th[0]:Q1,th[1]:Q2}
u=[x.subs(sub) for x in u]
a=I1+m1*(l1/2)**2+(m2+mp)*l1**2; b=I2+m2*(l2/2)**2+mp*l2**2; gg=l1*(m2*l2/2+mp*l2)
mine=[(a+b+2*gg*sp.cos(Q2))*A1+(b+gg*sp.cos(Q2))*A2-gg*sp.sin(Q2)*(2*W1*W2+W2**2),
      (b+gg*sp.cos(Q2))*A1+b*A2+gg*sp.sin(Q2)*W1**2]
for k in range(2): print('2link u',k+1, sp.simplify(sp.expand(u[k]-mine[k])))
print('a,b,g =',[sp.N(x.subs({I1:0.416739,m1:29.58,m2:15,mp:6,l1:0.4,l2:0.25,I2:0.205625})) for x in (a,b,gg)])
