"""Named slots of the kernel's small parameter and accumulator arrays.

The time-step kernel takes three flat arrays besides the state: ``fpar``
(float parameters set in Python before a batch), ``ipar`` (integer
parameters and counters) and ``acc`` (accumulators the kernel adds to and
Python reads at outputs). This module is the one table of their slots; the
kernels, the run, the restart files and the writers all use these names,
never a bare number. numba reads the module globals as compile-time
constants, so a name costs nothing in compiled code.

The numbers are part of the restart-file format (C-files store the arrays
whole): append new slots, never renumber.
"""

# --- fpar: float parameters --------------------------------------------------
F_DT = 0  # time step
F_SKIN = 1  # neighbour-list skin (sep × smallest radius, plus the contact's reach)
F_REACH = 2  # the contact model's reach: the gap across which it acts (0: none)
F_V0 = 4  # initial cell volume (area in 2D)
# 5, 6: unused (the servo's gains are its own parameters, control.servo)
F_FINALV = 7  # the segment's goal value (finalv)
F_GOAL_START = 8  # value of the monitored quantity at the segment start
F_MAXOVERLAP = 9  # fraction of the smaller radius beyond which the run stops
F_MAXMOVE = 10  # largest move in one step, as a fraction of the smallest radius
F_RMIN = 11  # smallest particle radius
F_RMEAN = 12  # mean particle radius (chi2's moment arm)
F_CHIMAX = 13  # algori=2 near-equilibrium threshold on 0.5 (chi1 + chi2)
# 14: unused (was the servo's integral gain)
F_E0 = 15  # energy at the start (stored + kinetic), for the runaway-energy guard
F_SIZE = 16

# --- ipar: integer parameters and counters ------------------------------------
I_ALGORI = 0  # 1 conventional, 2 quasi-static (§8.1.2)
I_NLOOP1 = 1  # algori=2: least cycles per deformation step
I_MAXLOOPS = 2  # algori=2: most cycles per deformation step
I_KROTAT = 3  # 0 free, 1 spin fixed, 2 translation fixed, 3 both (§8.2.6)
I_DIM = 4  # 2 or 3
I_GOAL_COMP = 5  # 0..5 component of igoal, or -1 for a fixed duration
I_GOAL_STRESS = 6  # 1 when igoal monitors a stress
I_GOAL_STEPS = 7  # steps left when the duration is fixed
I_IUPDTM = 8  # most steps between neighbour builds
I_SINCE_BUILD = 9  # steps since the last neighbour build
I_LOOP = 10  # cycle within the current deformation step (to resume after a rebuild)
I_BAD = 11  # index of the particle or contact that went bad
I_STIFF = 12  # 1 when a stress component is controlled (the servo needs the stiffness)
I_THREADS = 13  # threads of the kernel (a resumed run keeps them, so it continues bit for bit)
I_SIZE = 16

# --- acc: accumulators ---------------------------------------------------------
A_TIMER = 0  # time since the start of the run
A_WORK = 1  # work1t × V0
A_SLIDE = 2  # slidet × V0
A_VISCB = 3  # viscbt × V0
A_VISCC = 4  # viscct × V0
A_KIN = 5  # kinetic energy (last step)
A_POT = 6  # elastic energy in the contacts (last step)
A_CHI1 = 7  # force imbalance (§10.3.5)
A_CHI2 = 8  # moment imbalance (§10.3.9)
A_CHI3 = 9  # contact damping force over the mean contact force (§10.3.10)
A_CHI4 = 10  # body damping force over the mean contact force (§10.3.11)
A_PSI = 11  # stress-control error (§10.3.8)
A_LOOPS = 12  # cycles summed over deformation steps since the last output
A_DSTEPS = 13  # deformation steps since the last output
A_NCONTACT = 14  # contacts (last step)
A_NSLIDE = 15  # sliding contacts (last step)
A_CYCLES = 16  # all time steps (cycles) ever done
A_OVERLAP = 17  # mean overlap of the contacts (last step)
A_DRIFT = 18  # bound on any particle's move since the last neighbour build
A_PENDING = 19  # 19..27: V·L·dt of the last deformation, awaiting the stress after it
A_WORK_BODY = 28  # work of the body forces (gravity)
A_NBOUNDARY = 29  # boundary contacts (walls, membranes, platens; last step)
A_SIZE = 32
