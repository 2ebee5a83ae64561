# Writes examples/two_link_tocp_b{,_constrained}.toml from the case-A files with D given
# on the command line (D from examples/robots_direct.rs). Run from the repo root:
#   python3 bench/robots_gen_case_b.py 0.849336483
import sys
D=sys.argv[1]
for src,dst in [('two_link_tocp','two_link_tocp_b'),('two_link_tocp_constrained','two_link_tocp_b_constrained')]:
    s=open(f'examples/{src}.toml').read()
    s=s.replace(f'name = "{src}"',f'name = "{dst}"')
    s=s.replace('(0,0) -> (pi/2,pi/2)','(0,0) -> (D,D)').replace('case A)','case B)')
    s=s.replace('(case A','(case B').replace('torque bounds only (case A).','torque bounds only (case B).')
    s=s.replace('q(0) = (0, 0), q(tf) = (pi/2, pi/2)','q(0) = (0, 0), q(tf) = (D, D)')
    s=s.replace('''q1f = 1.5707963267948966   # pi/2, final shoulder angle, rad
q2f = 1.5707963267948966   # pi/2, final elbow angle, rad
''',f'''D = {D}        # final angle of both joints, rad: the unconstrained minimum time is the
                  # paper's 1.08187 s (found by examples/robots_direct.rs, docs/robots.md)
''')
    s=s.replace('final = "q1f"','final = "D"').replace('final = "q2f"','final = "D"')
    caseb = "# Case B: the symmetric move (0, 0) -> (D, D), D chosen so that the unconstrained\n# minimum time is the paper's 1.08187 s (its endpoints are not given).\n"
    s=s.replace('torque bounds only (case B).','torque bounds only (case B).\n'+caseb)
    s=s.replace('(case B, paper sec. 5.2.4, eqs 63-67).','(case B, paper sec. 5.2.4, eqs 63-67).\n'+caseb)
    open(f'examples/{dst}.toml','w').write(s)
