"""apo-mujoco: a MuJoCo arm driver for apo's remote-arm protocol (version 1).

The held part hangs on a simulated compliant wrist and touches the environment in MuJoCo;
each ``command`` runs one control period. Modules, one concern each:

* ``world``    -- the world file: reading, checking, the held part's clearance;
* ``model``    -- the MuJoCo model (MJCF) of a world;
* ``spatial``  -- quaternions and rotation vectors (numpy only);
* ``arm``      -- the types and interfaces the server needs of any arm;
* ``wrist``    -- the hand's hybrid position/force controller and the wrist's spring-damper;
* ``engine``   -- the simulated arm: engine steps, contact wrench, start checks;
* ``protocol`` -- the wire format and apo's units;
* ``server``   -- the TCP server, the session state machine and the watchdog;
* ``cli``      -- the command line.
"""

__version__ = "0.1.0"
