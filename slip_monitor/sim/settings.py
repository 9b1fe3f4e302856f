"""Settings of the physics cell (the ``cell`` section of config/nodes.yaml), checked on creation."""

from dataclasses import dataclass

from slip_monitor.settings import _validate, node_defaults, setting


@dataclass(frozen=True)
class CellSettings:
    """The ``cell`` section: the MuJoCo cell's palm, pads, gripper, contact and ground-truth settings."""

    timestep: float = setting('physics step [s]', 0.0, 0.01, lo_open=True)
    palm_mass: float = setting('mass of the gripper palm, the free body the arm carries [kg]', 0.0, 100.0,
                               lo_open=True)
    palm_inertia: float = setting('principal moment of inertia of the palm about its origin [kg m^2]', 0.0, 10.0,
                                  lo_open=True)
    pad_mass: float = setting('mass of each finger pad [kg]', 0.0, 10.0, lo_open=True)
    pad_half_size: float = setting('half edge of the square pad face [m]', 0.0, 0.1, lo_open=True)
    pad_half_thickness: float = setting('half thickness of a pad along the closing axis [m]', 0.0, 0.05,
                                        lo_open=True)
    tracking_frequency: float = setting('natural frequency of the palm\'s pose PD around the inverse-dynamics '
                                        'feed-forward [Hz]', 0.0, 1000.0, lo_open=True)
    tracking_damping: float = setting('damping ratio of the palm\'s pose PD', 0.0, 10.0, lo_open=True)
    contact_timeconst: float = setting('time constant of the ball-pad contacts [s]: soft enough (10-20 ms) '
                                       'that a sliding ball stays between the pads', 0.0, 1.0, lo_open=True)
    contact_dampratio: float = setting('damping ratio of the ball-pad contacts', 0.0, 10.0, lo_open=True)
    contact_impedance: float = setting('MuJoCo solimp d of the ball-pad contacts (constant over penetration)',
                                       0.0, 1.0, lo_open=True, hi_open=True)
    impratio: float = setting('friction-to-normal impedance ratio: high values stop the ball creeping', 1.0, 1e4)
    noslip_iterations: int = setting('iterations of MuJoCo\'s no-slip solver (about 50 hold the ball)', 0, 1000)
    noslip_tolerance: float = setting('no-slip solver tolerance (1e-15: the default leaves um/s creep)', 0.0, 1.0)
    min_gap: float = setting('smallest finger gap the gripper can close to [m]', 0.0, 1.0)
    max_gap: float = setting('widest finger gap the gripper can open to [m]', 0.0, 1.0, lo_open=True)
    gripper_speed: float = setting('fastest change of the finger gap [m/s]', 0.0, 10.0, lo_open=True)
    gripper_force: float = setting('largest force a pad can push with [N]', 0.0, 1e4, lo_open=True)
    settle_time: float = setting('time [s] the cell holds still at the start so the contacts settle; ground '
                                 'truth counts from its end', 0.0, 10.0)
    slide_speed: float = setting('the ball slides when the slip speed at a contact exceeds this [m/s]',
                                 0.0, 1.0, lo_open=True)

    def __post_init__(self):
        _validate(self, 'cell')
        if self.min_gap >= self.max_gap:
            raise ValueError(f'cell.min_gap={self.min_gap!r}; expected min_gap < cell.max_gap={self.max_gap!r}')

    @classmethod
    def defaults(cls):
        """The package's defaults from config/nodes.yaml."""
        return cls(**node_defaults('cell'))
