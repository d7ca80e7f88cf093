//! Where each quantity sits in the state vector, and the state read by name.

/// Where each quantity sits in the state vector.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct StateLayout {
    /// Number of road wheels n.
    pub wheels: usize,
    /// Number of internal (damper) states after the 2·(n + 2) mechanical ones.
    pub internal: usize,
}

impl StateLayout {
    /// Index of the hull vertical position z_b \[m\].
    pub const HULL: usize = 0;
    /// Index of the pitch angle phi \[rad\].
    pub const PITCH: usize = 1;
    /// Number of position coordinates (n + 2).
    pub fn positions(&self) -> usize {
        self.wheels + 2
    }
    /// Total state dimension 2·(n + 2) + internal.
    pub fn dim(&self) -> usize {
        2 * self.positions() + self.internal
    }
    /// Index of internal state k.
    pub fn internal(&self, k: usize) -> usize {
        2 * self.positions() + k
    }
    /// Index of wheel i's position (0-based i).
    pub fn wheel(&self, i: usize) -> usize {
        2 + i
    }
    /// Index of the velocity of position coordinate j.
    pub fn velocity(&self, j: usize) -> usize {
        self.positions() + j
    }
    /// Name of state j, for messages (wheels 1-based as in the output columns).
    pub fn name(&self, j: usize) -> String {
        let p = self.positions();
        if j >= 2 * p {
            return format!("damper_state_{}", j - 2 * p + 1);
        }
        let (base, prefix) = if j < p { (j, "") } else { (j - p, "v") };
        match base {
            0 => format!("{prefix}z_hull"),
            1 => format!("{prefix}pitch"),
            w => format!("{prefix}z_wheel_{}", w - 1),
        }
    }
}

impl StateLayout {
    /// The state vector `y` (of length [`StateLayout::dim`]) read by name.
    #[inline(always)]
    pub fn view<'a>(&self, y: &'a [f64]) -> StateView<'a> {
        debug_assert_eq!(y.len(), self.dim());
        StateView { layout: *self, y }
    }
}

/// The model's state vector read by name, so that no caller computes an index: positions
/// from the free state, up and nose-up positive \[m, rad\], then their rates
/// [m/s, rad/s], then the dampers' internal states.
#[derive(Debug, Clone, Copy)]
pub struct StateView<'a> {
    layout: StateLayout,
    y: &'a [f64],
}

impl<'a> StateView<'a> {
    /// Hull CG height z_b \[m\].
    #[inline(always)]
    pub fn z_hull(&self) -> f64 {
        self.y[StateLayout::HULL]
    }
    /// Pitch φ \[rad\], nose-up positive.
    #[inline(always)]
    pub fn pitch(&self) -> f64 {
        self.y[StateLayout::PITCH]
    }
    /// Hull vertical velocity [m/s].
    #[inline(always)]
    pub fn vz_hull(&self) -> f64 {
        self.y[self.layout.velocity(StateLayout::HULL)]
    }
    /// Pitch rate [rad/s].
    #[inline(always)]
    pub fn vpitch(&self) -> f64 {
        self.y[self.layout.velocity(StateLayout::PITCH)]
    }
    /// Wheel heights \[m\], front first.
    #[inline(always)]
    pub fn z_wheels(&self) -> &'a [f64] {
        let n = self.layout.wheels;
        &self.y[self.layout.wheel(0)..self.layout.wheel(0) + n]
    }
    /// Wheel vertical velocities [m/s], front first.
    #[inline(always)]
    pub fn v_wheels(&self) -> &'a [f64] {
        let (n, first) = (self.layout.wheels, self.layout.velocity(self.layout.wheel(0)));
        &self.y[first..first + n]
    }
}
