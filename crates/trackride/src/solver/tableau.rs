//! The coefficients of the Runge–Kutta pairs: Dormand–Prince 5(4) with Shampine's
//! dense-output weights, as in Hairer's `cdopri` and `contd5`; Tsitouras 5(4) with its
//! interpolant; DOP853 with its dense output; Verner's 6(5) pair with its interpolant.
//!
//! Each row of the stage matrix is an array, so that a formula can destructure
//! exactly the coefficients it uses; the zero entries (a72, e2, d2) are left out
//! rather than multiplied, which keeps the arithmetic that of `dopri5.f`.

/// The Butcher tableau of the Dormand–Prince 5(4) pair.
#[derive(Debug, Clone, Copy)]
pub(super) struct DormandPrince {
    /// Nodes c2…c5 [-]; c1 = 0 and c6 = c7 = 1.
    pub c: [f64; 4],
    /// Row 2 of the stage matrix: a21.
    pub a2: [f64; 1],
    /// Row 3: a31, a32.
    pub a3: [f64; 2],
    /// Row 4: a41…a43.
    pub a4: [f64; 3],
    /// Row 5: a51…a54.
    pub a5: [f64; 4],
    /// Row 6: a61…a65.
    pub a6: [f64; 5],
    /// Row 7, the fifth-order weights b1, b3…b6 (b2 = b7 = 0): the last stage is
    /// evaluated at the solution, which makes it the next step's first (FSAL).
    pub a7: [f64; 5],
    /// Error weights e1, e3…e7 (e2 = 0): fifth- minus fourth-order weights.
    pub e: [f64; 6],
}

/// The coefficients of `dopri5.f`.
pub(super) const DOPRI5: DormandPrince = DormandPrince {
    c: [0.2, 0.3, 0.8, 8.0 / 9.0],
    a2: [0.2],
    a3: [3.0 / 40.0, 9.0 / 40.0],
    a4: [44.0 / 45.0, -56.0 / 15.0, 32.0 / 9.0],
    a5: [
        19372.0 / 6561.0,
        -25360.0 / 2187.0,
        64448.0 / 6561.0,
        -212.0 / 729.0,
    ],
    a6: [
        9017.0 / 3168.0,
        -355.0 / 33.0,
        46732.0 / 5247.0,
        49.0 / 176.0,
        -5103.0 / 18656.0,
    ],
    a7: [
        35.0 / 384.0,
        500.0 / 1113.0,
        125.0 / 192.0,
        -2187.0 / 6784.0,
        11.0 / 84.0,
    ],
    e: [
        71.0 / 57600.0,
        -71.0 / 16695.0,
        71.0 / 1920.0,
        -17253.0 / 339200.0,
        22.0 / 525.0,
        -1.0 / 40.0,
    ],
};

/// Shampine's (1986) fifth-order-continuous dense output: the weights d1, d3…d7
/// (d2 = 0) of the slopes in the fourth coefficient of `contd5`.
pub(super) const SHAMPINE: [f64; 6] = [
    -12715105075.0 / 11282082432.0,
    87487479700.0 / 32700410799.0,
    -10690763975.0 / 1880347072.0,
    701980252875.0 / 199316789632.0,
    -1453857185.0 / 822651844.0,
    69997945.0 / 29380423.0,
];

/// Tsitouras' 5(4) pair (Ch. Tsitouras, *Runge–Kutta pairs of order 5(4) satisfying only
/// the first column simplifying assumption*, Comput. Math. Appl. 62, 2011), in the
/// digits of OrdinaryDiffEq.jl's `Tsit5`: nodes c2…c7 [-].
pub(super) const TSIT5_C: [f64; 6] = [0.161, 0.327, 0.9, 0.9800255409045097, 1.0, 1.0];
/// The stage matrix of Tsit5, row j (stage j + 1) holding a_{j+1,1}…a_{j+1,j}; row 6 is
/// the fifth-order weights b, which make stage 7 the solution's slope (FSAL).
pub(super) const TSIT5_A: [&[f64]; 7] = [
    &[],
    &[0.161],
    &[-0.008480655492356989, 0.335480655492357],
    &[2.8971530571054935, -6.359448489975075, 4.3622954328695815],
    &[
        5.325864828439257,
        -11.748883564062828,
        7.4955393428898365,
        -0.09249506636175525,
    ],
    &[
        5.86145544294642,
        -12.92096931784711,
        8.159367898576159,
        -0.071584973281401,
        -0.028269050394068383,
    ],
    &[
        0.09646076681806523,
        0.01,
        0.4798896504144996,
        1.379008574103742,
        -3.290069515436081,
        2.324710524099774,
    ],
];
/// The error weights of Tsit5's seven stages: fifth- minus fourth-order weights.
pub(super) const TSIT5_E: [f64; 7] = [
    -0.001780011052225777,
    -0.0008164344596567469,
    0.007880878010261995,
    -0.1447110071732629,
    0.5823571654525552,
    -0.45808210592918697,
    1.0 / 66.0,
];
/// Tsit5's free fourth-order interpolant: b_i(θ) = r_i1·θ + r_i2·θ² + r_i3·θ³ + r_i4·θ⁴,
/// y(t + θh) = y + h·Σ b_i(θ)·k_i (r_i1 = 0 but for the first stage).
pub(super) const TSIT5_R: [[f64; 4]; 7] = [
    [1.0, -2.763706197274826, 2.9132554618219126, -1.0530884977290216],
    [0.0, 0.13169999999999998, -0.2234, 0.1017],
    [0.0, 3.9302962368947516, -5.941033872131505, 2.490627285651253],
    [0.0, -12.411077166933676, 30.33818863028232, -16.548102889244902],
    [0.0, 37.50931341651104, -88.1789048947664, 47.37952196281928],
    [0.0, -27.896526289197286, 65.09189467479366, -34.87065786149661],
    [0.0, 1.5, -4.0, 2.5],
];

/// Hairer's DOP853 (`dop853.f`, Hairer, Nørsett & Wanner 1993, §II.10): the Dormand–Prince
/// 8(5,3) pair with its seventh-order dense output, in the digits of `dop853.f` as SciPy's
/// `dop853_coefficients.py` carries them.
/// Nodes c1…c16 [-] of DOP853: the twelve stages of the step, the last stage f(t + h, y1)
/// (c13 = 1) and the three stages of the dense output.
pub(super) const DOP853_C: [f64; 16] = [
    0.0,
    0.05260015195876773,
    0.0789002279381516,
    0.1183503419072274,
    0.2816496580927726,
    0.3333333333333333,
    0.25,
    0.3076923076923077,
    0.6512820512820513,
    0.6,
    0.8571428571428571,
    1.0,
    1.0,
    0.1,
    0.2,
    0.7777777777777778,
];
/// The stage matrix of DOP853, row j (stage j + 1) holding a_{j+1,1}…a_{j+1,j}; row 12 is
/// the eighth-order weights b, which make stage 13 the solution's slope, the next first stage.
pub(super) const DOP853_A: [&[f64]; 16] = [
    &[],
    &[0.05260015195876773],
    &[0.0197250569845379, 0.0591751709536137],
    &[0.02958758547680685, 0.0, 0.08876275643042054],
    &[0.2413651341592667, 0.0, -0.8845494793282861, 0.924834003261792],
    &[
        0.037037037037037035,
        0.0,
        0.0,
        0.17082860872947386,
        0.12546768756682242,
    ],
    &[
        0.037109375,
        0.0,
        0.0,
        0.17025221101954405,
        0.06021653898045596,
        -0.017578125,
    ],
    &[
        0.03709200011850479,
        0.0,
        0.0,
        0.17038392571223998,
        0.10726203044637328,
        -0.015319437748624402,
        0.008273789163814023,
    ],
    &[
        0.6241109587160757,
        0.0,
        0.0,
        -3.3608926294469414,
        -0.868219346841726,
        27.59209969944671,
        20.154067550477894,
        -43.48988418106996,
    ],
    &[
        0.47766253643826434,
        0.0,
        0.0,
        -2.4881146199716677,
        -0.590290826836843,
        21.230051448181193,
        15.279233632882423,
        -33.28821096898486,
        -0.020331201708508627,
    ],
    &[
        -0.9371424300859873,
        0.0,
        0.0,
        5.186372428844064,
        1.0914373489967295,
        -8.149787010746927,
        -18.52006565999696,
        22.739487099350505,
        2.4936055526796523,
        -3.0467644718982196,
    ],
    &[
        2.273310147516538,
        0.0,
        0.0,
        -10.53449546673725,
        -2.0008720582248625,
        -17.9589318631188,
        27.94888452941996,
        -2.8589982771350235,
        -8.87285693353063,
        12.360567175794303,
        0.6433927460157636,
    ],
    &[
        0.054293734116568765,
        0.0,
        0.0,
        0.0,
        0.0,
        4.450312892752409,
        1.8915178993145003,
        -5.801203960010585,
        0.3111643669578199,
        -0.1521609496625161,
        0.20136540080403034,
        0.04471061572777259,
    ],
    &[
        0.056167502283047954,
        0.0,
        0.0,
        0.0,
        0.0,
        0.0,
        0.25350021021662483,
        -0.2462390374708025,
        -0.12419142326381637,
        0.15329179827876568,
        0.00820105229563469,
        0.007567897660545699,
        -0.008298,
    ],
    &[
        0.03183464816350214,
        0.0,
        0.0,
        0.0,
        0.0,
        0.028300909672366776,
        0.053541988307438566,
        -0.05492374857139099,
        0.0,
        0.0,
        -0.00010834732869724932,
        0.0003825710908356584,
        -0.00034046500868740456,
        0.1413124436746325,
    ],
    &[
        -0.42889630158379194,
        0.0,
        0.0,
        0.0,
        0.0,
        -4.697621415361164,
        7.683421196062599,
        4.06898981839711,
        0.3567271874552811,
        0.0,
        0.0,
        0.0,
        -0.0013990241651590145,
        2.9475147891527724,
        -9.15095847217987,
    ],
];
/// The fifth-order error weights of stages 1…12 (Hairer's er1…er12).
pub(super) const DOP853_E5: [f64; 12] = [
    0.01312004499419488,
    0.0,
    0.0,
    0.0,
    0.0,
    -1.2251564463762044,
    -0.4957589496572502,
    1.6643771824549864,
    -0.35032884874997366,
    0.3341791187130175,
    0.08192320648511571,
    -0.022355307863886294,
];
/// The weights bhh1…bhh3 of the third-order estimate, of stages 1, 9 and 12.
pub(super) const DOP853_BHH: [f64; 3] = [0.2440944881889764, 0.7338466882816118, 0.022058823529411766];
/// The dense-output weights d4…d7 of stages 1…16 (Hairer's `d41`…`d716`).
pub(super) const DOP853_D: [[f64; 16]; 4] = [
    [
        -8.428938276109013,
        0.0,
        0.0,
        0.0,
        0.0,
        0.5667149535193777,
        -3.0689499459498917,
        2.38466765651207,
        2.117034582445028,
        -0.871391583777973,
        2.2404374302607883,
        0.6315787787694688,
        -0.08899033645133331,
        18.148505520854727,
        -9.194632392478356,
        -4.436036387594894,
    ],
    [
        10.427508642579134,
        0.0,
        0.0,
        0.0,
        0.0,
        242.28349177525817,
        165.20045171727028,
        -374.5467547226902,
        -22.113666853125306,
        7.733432668472264,
        -30.674084731089398,
        -9.332130526430229,
        15.697238121770845,
        -31.139403219565178,
        -9.35292435884448,
        35.81684148639408,
    ],
    [
        19.985053242002433,
        0.0,
        0.0,
        0.0,
        0.0,
        -387.0373087493518,
        -189.17813819516758,
        527.8081592054236,
        -11.57390253995963,
        6.8812326946963,
        -1.0006050966910838,
        0.7777137798053443,
        -2.778205752353508,
        -60.19669523126412,
        84.32040550667716,
        11.99229113618279,
    ],
    [
        -25.69393346270375,
        0.0,
        0.0,
        0.0,
        0.0,
        -154.18974869023643,
        -231.5293791760455,
        357.6391179106141,
        93.40532418362432,
        -37.45832313645163,
        104.0996495089623,
        29.8402934266605,
        -43.53345659001114,
        96.32455395918828,
        -39.17726167561544,
        -149.72683625798564,
    ],
];

/// Verner's "most efficient" 6(5) pair with its sixth-order interpolant (J. H. Verner,
/// *Numerically optimal Runge–Kutta pairs with interpolants*, Numer. Algorithms 53, 2010,
/// pp. 383–396), in the digits of OrdinaryDiffEq.jl's `Vern6` Float64 tableau
/// (`verner_tableaus.jl`, within one ulp of its rational one): nodes c1…c12 [-] of the
/// nine stages of the step (stage 9, c9 = 1, is f at the solution, the next step's first)
/// and the three stages of the dense output.
pub(super) const VERN6_C: [f64; 12] = [
    0.0,
    0.06,
    0.09593333333333333,
    0.1439,
    0.4973,
    0.9725,
    0.9995,
    1.0,
    1.0,
    0.5,
    0.828,
    0.28,
];
/// The stage matrix of Vern6, row j (stage j + 1) holding a_{j+1,1}…a_{j+1,j}; row 8 is
/// the sixth-order weights b, which make stage 9 the solution's slope (FSAL); rows 9…11
/// are the stages of the dense output, which use stage 9.
pub(super) const VERN6_A: [&[f64]; 12] = [
    &[],
    &[0.06],
    &[0.019239962962962962, 0.07669337037037037],
    &[0.035975, 0.0, 0.107925],
    &[1.3186834152331484, 0.0, -5.042058063628562, 4.220674648395414],
    &[
        -41.87259166432751,
        0.0,
        159.43256216313748,
        -122.11921356501004,
        5.531743066200053,
    ],
    &[
        -54.430156935316504,
        0.0,
        207.06725136501848,
        -158.61081378459,
        6.991816585950242,
        -0.01859723106220323,
    ],
    &[
        -54.66374178728198,
        0.0,
        207.95280625538936,
        -159.2889574744995,
        7.018743740796944,
        -0.018338785905045722,
        -0.0005119484997882099,
    ],
    &[
        0.03438957868357036,
        0.0,
        0.0,
        0.25826245556335037,
        0.4209371189673537,
        4.40539646966931,
        -176.48311902429865,
        172.36413340141507,
    ],
    &[
        0.016524159013572806,
        0.0,
        0.0,
        0.3053128187514179,
        0.2071200938201979,
        -1.293879140655123,
        57.11988411588149,
        -55.87979207510932,
        0.024830028297766014,
    ],
    &[
        0.038150081818627744,
        0.0,
        0.0,
        0.2502358252513705,
        0.3249441447817608,
        1.8224606658327962,
        -67.7137233269262,
        66.03587911808127,
        -0.0363881087495127,
        0.106441599909888,
    ],
    &[
        0.11178168039666012,
        0.0,
        0.0,
        0.025757505109345213,
        3.785140856363646,
        92.34088993695727,
        -3819.461508432344,
        3732.492711530704,
        -1.0756940209963033,
        -3.231539970732086,
        -4.707539085458635,
    ],
];
/// The error weights of Vern6's nine stages: the fifth-order embedded weights minus the
/// sixth-order ones (OrdinaryDiffEq's `btilde`; e2 = e3 = 0).
pub(super) const VERN6_E: [f64; 9] = [
    0.008623404282200854,
    0.0,
    0.0,
    -0.019434029953152708,
    0.028450072588037983,
    -2.1097110610652914,
    103.45854289996397,
    -101.39980461914912,
    0.03333333333333333,
];
/// Vern6's sixth-order interpolant: b_i(θ) = Σ_p R\[p\]\[i\]·θ^(p+1), p = 0…5, for the
/// twelve stages i, y(t + θh) = y + h·Σ b_i(θ)·k_i; b_i(1) are the weights b of the step,
/// so the interpolant is continuous across steps (only stage 1 has a θ¹ term).
pub(super) const VERN6_R: [[f64; 12]; 6] = [
    [1.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0],
    [
        -7.778593856495576,
        0.0,
        0.0,
        16.632102138279762,
        27.10835046149758,
        283.70753264670356,
        -11365.512865164834,
        11100.250191051131,
        -3.0022825150732126,
        -19.610347376201034,
        -18.23029074639409,
        -13.563796638614157,
    ],
    [
        27.0524385722671,
        0.0,
        0.0,
        -86.25583404770623,
        -140.58676162962996,
        -1471.3371557366656,
        58942.74718938947,
        -57567.067013355576,
        14.946122435958785,
        93.13370014508226,
        96.74593449012313,
        90.62137973668116,
    ],
    [
        -45.780190114576975,
        0.0,
        0.0,
        171.73305461826962,
        279.90447579689163,
        2929.3928569314394,
        -117353.43045697975,
        114614.48808378985,
        -27.826954732510288,
        -165.3493635542416,
        -199.08634973839895,
        -204.04515601697273,
    ],
    [
        36.723777410436384,
        0.0,
        0.0,
        -149.67744091315947,
        -243.95644583707966,
        -2553.17199842168,
        102281.77209230464,
        -99894.591091309,
        21.824672217437076,
        129.73901617804057,
        180.85605899200485,
        190.48135937835858,
    ],
    [
        -11.183042432947357,
        0.0,
        0.0,
        47.826380659879696,
        77.95131832728772,
        815.8141610498723,
        -32682.059078573824,
        31919.283963225014,
        -5.941557405812358,
        -37.91300539268019,
        -60.285352997334954,
        -63.493786459452856,
    ],
];

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_coefficients_are_consistent() {
        let t = DOPRI5;
        let sum = |r: &[f64]| r.iter().sum::<f64>();
        // Each row of the stage matrix sums to its node (c6 = c7 = 1).
        let rows: [(&[f64], f64); 6] = [
            (&t.a2, t.c[0]),
            (&t.a3, t.c[1]),
            (&t.a4, t.c[2]),
            (&t.a5, t.c[3]),
            (&t.a6, 1.0),
            (&t.a7, 1.0),
        ];
        for (k, (row, c)) in rows.iter().enumerate() {
            assert!((sum(row) - c).abs() < 1e-14, "row {}: {} vs {c}", k + 2, sum(row));
        }
        // The fifth-order weights integrate t^q exactly for q < 5 (at nodes 0, c3…c6).
        let nodes = [0.0, t.c[1], t.c[2], t.c[3], 1.0];
        for q in 1..5 {
            let quad: f64 = t.a7.iter().zip(nodes).map(|(b, c)| b * c.powi(q)).sum();
            assert!((quad - 1.0 / (q + 1) as f64).abs() < 1e-14, "q {q}: {quad}");
        }
        // The error weights are a difference of two consistent sets of weights, and
        // the dense output is exact on a constant slope: both sum to zero.
        assert!(sum(&t.e).abs() < 1e-16, "{}", sum(&t.e));
        assert!(sum(&SHAMPINE).abs() < 1e-14, "{}", sum(&SHAMPINE));
    }

    /// A rooted tree as the indices of its subtrees in the list of all trees.
    struct Tree {
        order: usize,
        children: Vec<usize>,
    }

    /// Every rooted tree of up to `max` vertices, by order: a tree of order n is a
    /// root over a multiset of trees whose orders sum to n − 1 (taken as non-decreasing
    /// index lists, so that each multiset comes once).
    fn rooted_trees(max: usize) -> Vec<Tree> {
        fn multisets(
            trees: &[Tree],
            left: usize,
            from: usize,
            cur: &mut Vec<usize>,
            out: &mut Vec<Vec<usize>>,
        ) {
            if left == 0 {
                out.push(cur.clone());
                return;
            }
            for i in from..trees.len() {
                if trees[i].order <= left {
                    cur.push(i);
                    multisets(trees, left - trees[i].order, i, cur, out);
                    cur.pop();
                }
            }
        }
        let mut trees = vec![Tree {
            order: 1,
            children: vec![],
        }];
        for n in 2..=max {
            let mut sets = Vec::new();
            multisets(&trees, n - 1, 0, &mut Vec::new(), &mut sets);
            trees.extend(sets.into_iter().map(|children| Tree { order: n, children }));
        }
        trees
    }

    /// Per tree, its elementary weights Φ_i (one per stage of the matrix `a` with nodes
    /// `c`) and its density γ: the order conditions read Σ b_i·Φ_i = 1/γ. A leaf under a
    /// vertex contributes its node c_i rather than the row sum Σ_j a_ij, which the row-sum
    /// condition checks apart.
    fn elementary_weights(trees: &[Tree], a: &[Vec<f64>], c: &[f64]) -> Vec<(Vec<f64>, f64)> {
        let s = a.len();
        let mut out: Vec<(Vec<f64>, f64)> = Vec::new();
        for t in trees {
            let mut phi = vec![1.0; s];
            let mut gamma = t.order as f64;
            for &k in &t.children {
                let (child, g) = &out[k];
                gamma *= g;
                for i in 0..s {
                    phi[i] *= if k == 0 {
                        c[i]
                    } else {
                        (0..s).map(|j| a[i][j] * child[j]).sum::<f64>()
                    };
                }
            }
            out.push((phi, gamma));
        }
        out
    }

    /// The largest |Σ w_i·Φ_i(t) − θ^|t|/γ(t)| over the trees t of order ≤ p that `keep`.
    fn worst_of(
        trees: &[Tree],
        ew: &[(Vec<f64>, f64)],
        w: &[f64],
        theta: f64,
        p: usize,
        keep: impl Fn(&Tree) -> bool,
    ) -> f64 {
        trees
            .iter()
            .zip(ew)
            .filter(|(t, _)| t.order <= p && keep(t))
            .map(|(t, (phi, gamma))| {
                let sum: f64 = w.iter().zip(phi).map(|(w, p)| w * p).sum();
                (sum - theta.powi(t.order as i32) / gamma).abs()
            })
            .fold(0.0, f64::max)
    }

    /// [`worst_of`] over every tree of order ≤ p.
    fn worst_condition(trees: &[Tree], ew: &[(Vec<f64>, f64)], w: &[f64], theta: f64, p: usize) -> f64 {
        worst_of(trees, ew, w, theta, p, |_| true)
    }

    #[test]
    fn vern6_satisfies_its_order_conditions() {
        let trees = rooted_trees(7);
        let count = |p: usize| trees.iter().filter(|t| t.order <= p).count();
        assert_eq!((count(5), count(6), count(7)), (17, 37, 85));
        // The twelve stages, the dense output's included, as a full matrix.
        let a: Vec<Vec<f64>> = VERN6_A
            .iter()
            .map(|row| (0..12).map(|j| row.get(j).copied().unwrap_or(0.0)).collect())
            .collect();
        for (i, row) in VERN6_A.iter().enumerate() {
            let sum: f64 = row.iter().sum();
            let size: f64 = row.iter().map(|v| v.abs()).sum();
            assert!(
                (sum - VERN6_C[i]).abs() < 1e-15 * size.max(1.0),
                "row {}: {sum} vs {}",
                i + 1,
                VERN6_C[i]
            );
        }
        let ew = elementary_weights(&trees, &a, &VERN6_C);
        let b: Vec<f64> = (0..12).map(|j| a[8][j]).collect();
        let bhat: Vec<f64> = (0..12)
            .map(|j| b[j] + VERN6_E.get(j).copied().unwrap_or(0.0))
            .collect();
        // The quadrature conditions (bushy trees) Σ b_i·c_i^(k−1) = 1/k: k ≤ 6 for b,
        // k ≤ 5 for the embedded weights.
        let bushy = |t: &Tree| t.children.iter().all(|&k| k == 0);
        let worst = worst_of(&trees, &ew, &b, 1.0, 6, bushy);
        assert!(worst < 1e-13, "b quadrature: {worst:e}");
        let worst = worst_of(&trees, &ew, &bhat, 1.0, 5, bushy);
        assert!(worst < 1e-13, "bhat quadrature: {worst:e}");
        // All 37 conditions of order ≤ 6 for b, all 17 of order ≤ 5 for the embedded
        // weights. Their bound is the coefficients' own rounding: a one-ulp change of a
        // coefficient near 200 moves Σ b_i·(A·c)_i by ~1e-12 (exact rational arithmetic on
        // these Float64 digits leaves 6.8e-13 there), against 1e-6 and more for a condition
        // the weights do not meet: the seventh-order ones, and the sixth-order ones for the
        // embedded weights.
        let worst = worst_condition(&trees, &ew, &b, 1.0, 6);
        eprintln!("b: order-6 conditions within {worst:e}");
        assert!(worst < 2e-12, "b: {worst:e}");
        assert!(worst_condition(&trees, &ew, &b, 1.0, 7) > 1e-7);
        let worst = worst_condition(&trees, &ew, &bhat, 1.0, 5);
        eprintln!("bhat: order-5 conditions within {worst:e}");
        assert!(worst < 2e-12, "bhat: {worst:e}");
        assert!(worst_condition(&trees, &ew, &bhat, 1.0, 6) > 1e-4);
        // The interpolant is of order 6 at every fraction θ of the step (the conditions
        // Σ b_i(θ)·Φ_i = θ^|t|/γ), with the step's own weights at θ = 1.
        for theta in [0.1f64, 0.37, 0.5, 0.8, 1.0] {
            let bt: Vec<f64> = (0..12)
                .map(|i| {
                    (0..6)
                        .map(|p| VERN6_R[p][i] * theta.powi(p as i32 + 1))
                        .sum::<f64>()
                })
                .collect();
            let worst = worst_condition(&trees, &ew, &bt, theta, 6);
            eprintln!("interpolant at θ = {theta}: order-6 conditions within {worst:e}");
            // (Its weights are sums of terms up to 1e5: their round-off, 1e-11, bounds it.)
            assert!(worst < 5e-11, "θ {theta}: {worst:e}");
            assert!(worst_condition(&trees, &ew, &bt, theta, 7) > 1e-8, "θ {theta}");
        }
        // Σ_i b_i(θ) = θ: the weights of θ¹ sum to 1, those of the higher powers to 0 (which
        // the dense output uses to weigh slope differences).
        for (p, r) in VERN6_R.iter().enumerate() {
            let sum: f64 = r.iter().sum();
            let expect = if p == 0 { 1.0 } else { 0.0 };
            assert!((sum - expect).abs() < 1e-10, "θ^{}: {sum}", p + 1);
        }
        for i in 0..12 {
            let at1: f64 = (0..6).map(|p| VERN6_R[p][i]).sum();
            assert!((at1 - b[i]).abs() < 1e-10, "stage {}: {at1} vs {}", i + 1, b[i]);
        }
    }
}
