//! Adaptive Dormand–Prince 8(5,3) (DOP853) with FSAL and its 7th-order
//! dense output, over the same [`OdeSystem`]s as [`rk45`](crate::rk45).
//!
//! The method and its step-size control are those of Hairer, Nørsett &
//! Wanner, *Solving Ordinary Differential Equations I*, §II.10 and their
//! `dop853` code: twelve stages, an 8th-order solution, the error estimated
//! from the embedded 5th- and 3rd-order solutions combined as
//! `err = |h| · e5² / √((e5² + 0.01 · e3²) · n)` (RMS norms over the first
//! `error_dim` components, scaled by `abs_tol + rel_tol · max(|y0|, |y1|)`),
//! `h_new = h · clamp(safety · err^(−α) · err_old^β, min_factor,
//! max_factor)` with `α = 1/8 − 0.2 β`, and their initial step for order 8.
//! Twelve evaluations per step (the last is the first of the next step);
//! dense output costs three more per step, and only for steps whose
//! interpolant is asked for ([`Dop853Step::dense`]).
//!
//! The pair is [`Dop853`], a [`RungeKuttaPair`] stepped by the shared
//! driver [`adaptive::integrate`], like the 5(4) pair.
//!
//! At the tight tolerances of the planner (`3e-10`) the 8th-order pair takes
//! about a fifth of the steps of the 5(4) pair, and about half its
//! evaluations (`benches/simulate.rs` measures both).

// The coefficients are written with all the digits Hairer publishes, so
// that they can be compared with the source; the compiler rounds them.
#![allow(clippy::excessive_precision)]

use crate::adaptive::{self, RungeKuttaPair};
use crate::ode::{Control, IntegrationError, OdeSystem, Solution, Stats};

// Coefficients of Hairer's `dop853` (the nodes c_i are not needed: the
// systems are autonomous). `Aij`: stage i (0-based) from stage j.
const A10: f64 = 5.260_015_195_876_773_187_855_875_444_88e-2;
const A20: f64 = 1.972_505_698_453_789_945_445_953_291_83e-2;
const A21: f64 = 5.917_517_095_361_369_836_337_859_875_49e-2;
const A30: f64 = 2.958_758_547_680_684_918_168_929_937_75e-2;
const A32: f64 = 8.876_275_643_042_054_754_506_789_813_24e-2;
const A40: f64 = 2.413_651_341_592_666_855_023_697_986_65e-1;
const A42: f64 = -8.845_494_793_282_860_853_448_649_627_17e-1;
const A43: f64 = 9.248_340_032_617_920_031_157_379_665_43e-1;
const A50: f64 = 3.703_703_703_703_703_703_703_703_703_7e-2;
const A53: f64 = 1.708_286_087_294_738_712_796_044_821_73e-1;
const A54: f64 = 1.254_676_875_668_224_250_166_918_141_23e-1;
const A60: f64 = 3.710_937_5e-2;
const A63: f64 = 1.702_522_110_195_440_393_149_780_602_72e-1;
const A64: f64 = 6.021_653_898_045_596_068_502_193_972_83e-2;
const A65: f64 = -1.757_812_5e-2;
const A70: f64 = 3.709_200_011_850_479_271_087_793_198_36e-2;
const A73: f64 = 1.703_839_257_122_399_938_102_140_547_05e-1;
const A74: f64 = 1.072_620_304_463_732_846_518_091_991_68e-1;
const A75: f64 = -1.531_943_774_862_440_175_279_361_582_36e-2;
const A76: f64 = 8.273_789_163_814_022_887_584_737_660_02e-3;
const A80: f64 = 6.241_109_587_160_757_171_144_295_778_12e-1;
const A83: f64 = -3.360_892_629_446_941_294_068_571_098_25;
const A84: f64 = -8.682_193_468_417_260_068_181_898_914_53e-1;
const A85: f64 = 2.759_209_969_944_670_830_494_156_007_97e1;
const A86: f64 = 2.015_406_755_047_789_340_861_867_889_79e1;
const A87: f64 = -4.348_988_418_106_995_884_773_662_551_44e1;
const A90: f64 = 4.776_625_364_382_643_658_904_339_085_27e-1;
const A93: f64 = -2.488_114_619_971_667_641_926_425_864_68;
const A94: f64 = -5.902_908_268_368_429_963_714_464_757_43e-1;
const A95: f64 = 2.123_005_144_818_119_423_472_889_498_97e1;
const A96: f64 = 1.527_923_363_288_242_358_325_969_229_38e1;
const A97: f64 = -3.328_821_096_898_486_291_944_532_655_87e1;
const A98: f64 = -2.033_120_170_850_862_613_582_229_285_93e-2;
const A100: f64 = -9.371_424_300_859_873_257_170_402_165_8e-1;
const A103: f64 = 5.186_372_428_844_063_708_300_238_532_09;
const A104: f64 = 1.091_437_348_996_729_578_185_002_546_54;
const A105: f64 = -8.149_787_010_746_926_125_139_972_673_57;
const A106: f64 = -1.852_006_565_999_695_986_415_661_807_01e1;
const A107: f64 = 2.273_948_709_935_050_428_189_700_567_34e1;
const A108: f64 = 2.493_605_552_679_652_389_870_893_967_62;
const A109: f64 = -3.046_764_471_898_219_500_382_366_902_2;
const A110: f64 = 2.273_310_147_516_538_207_923_597_684_49;
const A113: f64 = -1.053_449_546_673_725_019_840_666_898_79e1;
const A114: f64 = -2.000_872_058_224_862_499_096_757_184_44;
const A115: f64 = -1.795_893_186_311_879_891_727_659_505_34e1;
const A116: f64 = 2.794_888_452_941_996_005_084_998_088_37e1;
const A117: f64 = -2.858_998_277_135_023_694_740_655_086_74;
const A118: f64 = -8.872_856_933_530_629_544_335_492_892_58;
const A119: f64 = 1.236_056_717_579_430_306_472_662_015_28e1;
const A1110: f64 = 6.433_927_460_157_635_303_559_704_840_46e-1;
// 8th-order weights (stages 0 and 5..=11).
const B0: f64 = 5.429_373_411_656_876_223_805_357_663_63e-2;
const B5: f64 = 4.450_312_892_752_408_881_441_139_505_66;
const B6: f64 = 1.891_517_899_314_500_383_042_815_990_44;
const B7: f64 = -5.801_203_960_010_584_781_467_211_422_7;
const B8: f64 = 3.111_643_669_578_198_944_089_160_623_7e-1;
const B9: f64 = -1.521_609_496_625_160_785_561_788_068_05e-1;
const B10: f64 = 2.013_654_008_040_303_483_747_765_375_01e-1;
const B11: f64 = 4.471_061_572_777_259_051_768_855_690_43e-2;
// 3rd-order error estimate: the 8th-order increment minus these.
const BHH0: f64 = 0.244_094_488_188_976_377_952_755_905_512;
const BHH8: f64 = 0.733_846_688_281_611_857_341_361_741_547;
const BHH11: f64 = 0.220_588_235_294_117_647_058_823_529_412e-1;
// 5th-order error estimate.
const ER0: f64 = 0.131_200_449_941_948_807_325_010_299_6e-1;
const ER5: f64 = -0.122_515_644_637_620_444_072_056_975_3e1;
const ER6: f64 = -0.495_758_949_657_250_191_521_407_995_2;
const ER7: f64 = 0.166_437_718_245_498_653_696_153_041_5e1;
const ER8: f64 = -0.350_328_848_749_973_681_688_648_729_0;
const ER9: f64 = 0.334_179_118_713_017_479_029_731_884_1;
const ER10: f64 = 0.819_232_064_851_157_124_657_074_261_3e-1;
const ER11: f64 = -0.223_553_078_638_862_952_588_442_784_5e-1;
// Extra stages of the dense output (13..=15 from 0..=14; stage 12 is the
// FSAL evaluation at the step's end).
const A13_0: f64 = 5.616_750_228_304_795_233_929_092_196_81e-2;
const A13_6: f64 = 2.535_002_102_166_248_110_887_947_653_33e-1;
const A13_7: f64 = -2.462_390_374_708_024_899_174_414_754_41e-1;
const A13_8: f64 = -1.241_914_232_638_163_604_690_101_406_26e-1;
const A13_9: f64 = 1.532_917_982_787_656_973_120_632_268_5e-1;
const A13_10: f64 = 8.201_052_295_634_689_884_916_666_020_57e-3;
const A13_11: f64 = 7.567_897_660_545_699_761_386_035_895_84e-3;
const A13_12: f64 = -8.298e-3;
const A14_0: f64 = 3.183_464_816_350_214_050_607_684_732_61e-2;
const A14_5: f64 = 2.830_090_967_236_677_552_883_229_614_02e-2;
const A14_6: f64 = 5.354_198_830_743_856_762_237_973_843_72e-2;
const A14_7: f64 = -5.492_374_857_139_098_846_465_693_403_06e-2;
const A14_10: f64 = -1.083_473_286_972_493_228_585_093_169_94e-4;
const A14_11: f64 = 3.825_710_908_356_584_129_549_201_923_23e-4;
const A14_12: f64 = -3.404_650_086_874_045_608_029_771_144_92e-4;
const A14_13: f64 = 1.413_124_436_746_325_002_780_746_183_66e-1;
const A15_0: f64 = -4.288_963_015_837_919_234_085_735_386_92e-1;
const A15_5: f64 = -4.697_621_415_361_163_843_144_494_472_06;
const A15_6: f64 = 7.683_421_196_062_599_041_842_409_538_78;
const A15_7: f64 = 4.068_989_818_397_110_079_702_135_543_31;
const A15_8: f64 = 3.567_271_874_552_811_092_706_695_430_21e-1;
const A15_12: f64 = -1.399_024_165_159_014_621_294_180_097_34e-3;
const A15_13: f64 = 2.947_514_789_152_772_338_955_627_214_9;
const A15_14: f64 = -9.150_958_472_179_870_010_818_701_871_38;
/// Dense output: rows 3..=6 of the interpolant, over stages 0 and 5..=15
/// (index `s − 4` for `s ≥ 5`, 0 for stage 0).
const D: [[f64; 12]; 4] = [
    [
        -0.842_893_827_610_901_286_513_534_911_42e1,
        0.566_714_953_519_377_769_625_317_835_90,
        -0.306_894_994_594_989_169_127_973_047_27e1,
        0.238_466_765_651_206_982_877_281_496_80e1,
        0.211_703_458_244_502_827_671_551_499_46e1,
        -0.871_391_583_777_972_992_067_899_074_90,
        0.224_043_743_026_078_827_585_417_716_50e1,
        0.631_578_778_769_468_818_155_702_492_90,
        -0.889_903_364_513_333_108_206_981_174_00e-1,
        0.181_485_055_208_547_272_566_564_049_62e2,
        -0.919_463_239_247_835_540_004_519_844_36e1,
        -0.443_603_638_759_489_396_643_105_720_00e1,
    ],
    [
        0.104_275_086_425_791_346_034_131_510_09e2,
        0.242_283_491_775_258_182_884_301_753_19e3,
        0.165_200_451_717_270_281_985_053_948_87e3,
        -0.374_546_754_722_690_202_795_183_121_52e3,
        -0.221_136_668_531_253_060_362_709_385_78e2,
        0.773_343_266_847_226_383_896_038_988_08e1,
        -0.306_740_847_310_893_981_820_612_136_26e2,
        -0.933_213_052_643_022_787_295_672_217_06e1,
        0.156_972_381_217_708_438_861_310_910_75e2,
        -0.311_394_032_195_651_776_772_828_504_11e2,
        -0.935_292_435_884_447_838_657_138_626_64e1,
        0.358_168_414_863_940_837_524_658_985_40e2,
    ],
    [
        0.199_850_532_420_024_338_209_876_536_17e2,
        -0.387_037_308_749_351_765_551_059_017_42e3,
        -0.189_178_138_195_167_568_828_308_383_28e3,
        0.527_808_159_205_423_649_005_610_166_86e3,
        -0.115_739_025_399_596_301_261_418_711_34e2,
        0.688_123_269_469_630_001_696_669_226_61e1,
        -0.100_060_509_669_108_384_031_838_609_80e1,
        0.777_713_779_805_344_320_928_692_657_40,
        -0.277_820_575_235_350_840_659_320_043_39e1,
        -0.601_966_952_312_641_207_582_673_808_46e2,
        0.843_204_055_066_771_610_181_599_037_84e2,
        0.119_922_911_361_827_893_280_351_300_30e2,
    ],
    [
        -0.256_939_334_627_037_490_033_125_861_29e2,
        -0.154_189_748_690_236_433_740_539_936_27e3,
        -0.231_529_379_176_045_495_675_360_391_09e3,
        0.357_639_117_910_614_123_782_853_499_10e3,
        0.934_053_241_836_243_100_039_076_917_04e2,
        -0.374_583_231_364_516_331_568_751_393_51e2,
        0.104_099_649_508_962_300_451_472_461_84e3,
        0.298_402_934_266_605_031_233_443_635_79e2,
        -0.435_334_565_900_111_437_544_321_750_58e2,
        0.963_245_539_591_882_829_483_949_506_00e2,
        -0.391_772_616_756_154_391_652_314_861_72e2,
        -0.149_726_836_257_985_625_814_221_252_76e3,
    ],
];

/// Stages of one step: 0..=11 of the method, 12 the evaluation at its end.
type Stages<const N: usize> = [[f64; N]; 13];

/// One accepted step of [`integrate`], with what its dense output needs.
pub struct Dop853Step<'a, const N: usize, S> {
    /// Start time of the step, s.
    pub t0: f64,
    /// Step size, s (`t0 + h` is the end, exactly the final time on the
    /// last step).
    pub h: f64,
    /// State at `t0`.
    pub y0: &'a [f64; N],
    /// State at `t0 + h`.
    pub y1: &'a [f64; N],
    k: &'a Stages<N>,
    sys: &'a S,
}

/// The 7th-order interpolant of one step, for the first `M` components.
#[derive(Clone, Copy, Debug)]
pub struct Dense<const M: usize> {
    y0: [f64; M],
    /// Hairer's `cont` rows after `y0`: `y(θ) = y0 + θ(r0 + (1−θ)(r1 + θ(r2 + …)))`.
    rows: [[f64; M]; 7],
}

impl<const M: usize> Dense<M> {
    /// The interpolant at `t0 + θ·h`, `θ ∈ [0, 1]`: `y0` at 0 and `y1` at 1
    /// (to rounding).
    pub fn at(&self, theta: f64) -> [f64; M] {
        let th1 = 1.0 - theta;
        std::array::from_fn(|i| {
            let r = &self.rows;
            let tail = r[3][i] + theta * (r[4][i] + th1 * (r[5][i] + theta * r[6][i]));
            self.y0[i] + theta * (r[0][i] + th1 * (r[1][i] + theta * (r[2][i] + th1 * tail)))
        })
    }
}

impl<const N: usize, S: OdeSystem<N>> Dop853Step<'_, N, S> {
    /// The step's 7th-order continuous extension for the first `M`
    /// components (`M ≤ N`): three more evaluations of the system.
    #[allow(clippy::needless_range_loop)] // Index loops over several arrays read as the formulas.
    pub fn dense<const M: usize>(&self) -> Dense<M> {
        const { assert!(M <= N, "interpolate at most N components") };
        let (k, h, y0) = (self.k, self.h, self.y0);
        let mut yt = [0.0; N];
        let mut k13 = [0.0; N];
        let mut k14 = [0.0; N];
        let mut k15 = [0.0; N];
        for i in 0..N {
            yt[i] = y0[i]
                + h * (A13_0 * k[0][i]
                    + A13_6 * k[6][i]
                    + A13_7 * k[7][i]
                    + A13_8 * k[8][i]
                    + A13_9 * k[9][i]
                    + A13_10 * k[10][i]
                    + A13_11 * k[11][i]
                    + A13_12 * k[12][i]);
        }
        self.sys.eval(&yt, &mut k13);
        for i in 0..N {
            yt[i] = y0[i]
                + h * (A14_0 * k[0][i]
                    + A14_5 * k[5][i]
                    + A14_6 * k[6][i]
                    + A14_7 * k[7][i]
                    + A14_10 * k[10][i]
                    + A14_11 * k[11][i]
                    + A14_12 * k[12][i]
                    + A14_13 * k13[i]);
        }
        self.sys.eval(&yt, &mut k14);
        for i in 0..N {
            yt[i] = y0[i]
                + h * (A15_0 * k[0][i]
                    + A15_5 * k[5][i]
                    + A15_6 * k[6][i]
                    + A15_7 * k[7][i]
                    + A15_8 * k[8][i]
                    + A15_12 * k[12][i]
                    + A15_13 * k13[i]
                    + A15_14 * k14[i]);
        }
        self.sys.eval(&yt, &mut k15);
        let mut rows = [[0.0; M]; 7];
        let mut y0m = [0.0; M];
        for i in 0..M {
            let dy = self.y1[i] - y0[i];
            let bspl = h * k[0][i] - dy;
            y0m[i] = y0[i];
            rows[0][i] = dy;
            rows[1][i] = bspl;
            rows[2][i] = dy - h * k[12][i] - bspl;
            for (r, d) in D.iter().enumerate() {
                let mut sum = d[0] * k[0][i];
                for s in 5..=12 {
                    sum += d[s - 4] * k[s][i];
                }
                sum += d[9] * k13[i] + d[10] * k14[i] + d[11] * k15[i];
                rows[3 + r][i] = h * sum;
            }
        }
        Dense { y0: y0m, rows }
    }
}

/// The stages of the 8(5,3) pair: 0..=11 of the method, 12 `F` at the
/// step's end (FSAL).
pub struct Dop853<const N: usize> {
    k: Stages<N>,
    /// The state at the current stage, then the 8th-order increment.
    yt: [f64; N],
}

impl<const N: usize> Dop853<N> {
    /// Stages 1..=6 of a step of size `h` from `y`.
    #[allow(clippy::needless_range_loop)] // Index loops over several arrays of length N read as the formulas and vectorise.
    fn stages_1_to_6<S: OdeSystem<N>>(&mut self, sys: &S, y: &[f64; N], h: f64) {
        let Self { k, yt } = self;
        let [k0, k1, k2, k3, k4, k5, k6, ..] = k;
        // The stage coefficients times h, once per step.
        #[rustfmt::skip]
        let [a10, a20, a21, a30, a32, a40, a42, a43, a50, a53, a54, a60, a63, a64, a65] = [
            A10, A20, A21, A30, A32, A40, A42, A43, A50, A53, A54, A60, A63, A64, A65,
        ]
        .map(|a| h * a);
        for i in 0..N {
            yt[i] = y[i] + a10 * k0[i];
        }
        sys.eval(yt, k1);
        for i in 0..N {
            yt[i] = y[i] + (a20 * k0[i] + a21 * k1[i]);
        }
        sys.eval(yt, k2);
        for i in 0..N {
            yt[i] = y[i] + (a30 * k0[i] + a32 * k2[i]);
        }
        sys.eval(yt, k3);
        for i in 0..N {
            yt[i] = y[i] + (a40 * k0[i] + a42 * k2[i] + a43 * k3[i]);
        }
        sys.eval(yt, k4);
        for i in 0..N {
            yt[i] = y[i] + (a50 * k0[i] + a53 * k3[i] + a54 * k4[i]);
        }
        sys.eval(yt, k5);
        for i in 0..N {
            yt[i] = y[i] + (a60 * k0[i] + a63 * k3[i] + a64 * k4[i] + a65 * k5[i]);
        }
        sys.eval(yt, k6);
    }

    /// Stages 7..=11 of a step of size `h` from `y`, after 0..=6.
    #[allow(clippy::needless_range_loop)] // Index loops over several arrays of length N read as the formulas and vectorise.
    fn stages_7_to_11<S: OdeSystem<N>>(&mut self, sys: &S, y: &[f64; N], h: f64) {
        let Self { k, yt } = self;
        let [k0, _, _, k3, k4, k5, k6, k7, k8, k9, k10, k11, _] = k;
        // The stage coefficients times h, once per step.
        #[rustfmt::skip]
        let [
            a70, a73, a74, a75, a76, a80, a83, a84, a85, a86, a87, a90, a93, a94, a95, a96, a97,
            a98, a100, a103, a104, a105, a106, a107, a108, a109, a110, a113, a114, a115, a116,
            a117, a118, a119, a1110,
        ] = [
            A70, A73, A74, A75, A76, A80, A83, A84, A85, A86, A87, A90, A93, A94, A95, A96, A97,
            A98, A100, A103, A104, A105, A106, A107, A108, A109, A110, A113, A114, A115, A116,
            A117, A118, A119, A1110,
        ]
        .map(|a| h * a);
        for i in 0..N {
            yt[i] = y[i] + (a70 * k0[i] + a73 * k3[i] + a74 * k4[i] + a75 * k5[i] + a76 * k6[i]);
        }
        sys.eval(yt, k7);
        for i in 0..N {
            yt[i] = y[i]
                + (a80 * k0[i]
                    + a83 * k3[i]
                    + a84 * k4[i]
                    + a85 * k5[i]
                    + a86 * k6[i]
                    + a87 * k7[i]);
        }
        sys.eval(yt, k8);
        for i in 0..N {
            yt[i] = y[i]
                + (a90 * k0[i]
                    + a93 * k3[i]
                    + a94 * k4[i]
                    + a95 * k5[i]
                    + a96 * k6[i]
                    + a97 * k7[i]
                    + a98 * k8[i]);
        }
        sys.eval(yt, k9);
        for i in 0..N {
            yt[i] = y[i]
                + (a100 * k0[i]
                    + a103 * k3[i]
                    + a104 * k4[i]
                    + a105 * k5[i]
                    + a106 * k6[i]
                    + a107 * k7[i]
                    + a108 * k8[i]
                    + a109 * k9[i]);
        }
        sys.eval(yt, k10);
        for i in 0..N {
            yt[i] = y[i]
                + (a110 * k0[i]
                    + a113 * k3[i]
                    + a114 * k4[i]
                    + a115 * k5[i]
                    + a116 * k6[i]
                    + a117 * k7[i]
                    + a118 * k8[i]
                    + a119 * k9[i]
                    + a1110 * k10[i]);
        }
        sys.eval(yt, k11);
    }

    /// The 8th-order solution `y_new` from `y` after stages 0..=11, and
    /// the error norm from the embedded 5th- and 3rd-order solutions.
    #[allow(clippy::needless_range_loop)] // Index loops over several arrays of length N read as the formulas and vectorise.
    fn solution_and_error(
        &mut self,
        y: &[f64; N],
        h: f64,
        y_new: &mut [f64; N],
        c: &Control,
    ) -> f64 {
        let Self { k, yt } = self;
        let [k0, _, _, _, _, k5, k6, k7, k8, k9, k10, k11, _] = k;
        // The 8th-order increment, kept in `yt` for the 3rd-order estimate.
        for i in 0..N {
            yt[i] = B0 * k0[i]
                + B5 * k5[i]
                + B6 * k6[i]
                + B7 * k7[i]
                + B8 * k8[i]
                + B9 * k9[i]
                + B10 * k10[i]
                + B11 * k11[i];
            y_new[i] = y[i] + h * yt[i];
        }
        let dim = c.error_dim.min(N);
        let mut err5 = 0.0;
        let mut err3 = 0.0;
        for i in 0..dim {
            let sk = c.abs_tol + c.rel_tol * y[i].abs().max(y_new[i].abs());
            let e3 = yt[i] - BHH0 * k0[i] - BHH8 * k8[i] - BHH11 * k11[i];
            let e5 = ER0 * k0[i]
                + ER5 * k5[i]
                + ER6 * k6[i]
                + ER7 * k7[i]
                + ER8 * k8[i]
                + ER9 * k9[i]
                + ER10 * k10[i]
                + ER11 * k11[i];
            err3 += (e3 / sk).powi(2);
            err5 += (e5 / sk).powi(2);
        }
        let mut deno = err5 + 0.01 * err3;
        if deno <= 0.0 {
            deno = 1.0;
        }
        h.abs() * err5 * (1.0 / (deno * dim as f64)).sqrt()
    }
}

impl<const N: usize> RungeKuttaPair<N> for Dop853<N> {
    const INITIAL_STEP_EXPONENT: f64 = 1.0 / 8.0;

    fn new() -> Self {
        Self {
            k: [[0.0; N]; 13],
            yt: [0.0; N],
        }
    }

    fn alpha(beta: f64) -> f64 {
        1.0 / 8.0 - 0.2 * beta
    }

    fn first_stage(&self) -> &[f64; N] {
        &self.k[0]
    }

    fn first_stage_mut(&mut self) -> &mut [f64; N] {
        &mut self.k[0]
    }

    /// Eleven evaluations (stages 1..=11); `F(y_new)` waits for
    /// [`complete`](RungeKuttaPair::complete), so that a rejected step does
    /// not pay for it.
    fn attempt<S: OdeSystem<N>>(
        &mut self,
        sys: &S,
        y: &[f64; N],
        h: f64,
        y_new: &mut [f64; N],
        c: &Control,
        stats: &mut Stats,
    ) -> f64 {
        self.stages_1_to_6(sys, y, h);
        self.stages_7_to_11(sys, y, h);
        stats.evaluations += 11;
        self.solution_and_error(y, h, y_new, c)
    }

    fn complete<S: OdeSystem<N>>(&mut self, sys: &S, y_new: &[f64; N], stats: &mut Stats) {
        sys.eval(y_new, &mut self.k[12]);
        stats.evaluations += 1;
    }

    fn advance(&mut self) {
        self.k[0] = self.k[12];
    }
}

/// Integrates `y' = F(y)` from `y(0) = y0` to `t_end ≥ 0` with DOP853,
/// landing exactly on `t_end`. `observer` sees every accepted step (for
/// dense output). Same contract as [`rk45::integrate`](crate::rk45::integrate).
pub fn integrate<const N: usize, S, O>(
    sys: &S,
    y0: &[f64; N],
    t_end: f64,
    c: &Control,
    mut observer: O,
) -> Result<Solution<N>, IntegrationError>
where
    S: OdeSystem<N>,
    O: FnMut(&Dop853Step<'_, N, S>),
{
    adaptive::integrate::<N, Dop853<N>, S, _>(sys, y0, t_end, c, |step| {
        observer(&Dop853Step {
            t0: step.t0,
            h: step.h,
            y0: step.y0,
            y1: step.y1,
            k: &step.stages.k,
            sys,
        })
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    /// `y' = λ y` in two components with different rates.
    struct Exp;
    impl OdeSystem<2> for Exp {
        fn eval(&self, y: &[f64; 2], dy: &mut [f64; 2]) {
            *dy = [-y[0], 2.0 * y[1]];
        }
    }

    /// A harmonic oscillator `x'' = −x`, whose solution is known everywhere.
    struct Oscillator;
    impl OdeSystem<2> for Oscillator {
        fn eval(&self, y: &[f64; 2], dy: &mut [f64; 2]) {
            *dy = [y[1], -y[0]];
        }
    }

    fn control(tol: f64) -> Control {
        crate::rk45::test_control(tol, 2)
    }

    /// Global error of an exponential follows the tolerance.
    #[test]
    fn exponential_is_accurate_to_tolerance() {
        let sol = integrate(&Exp, &[1.0, 1.0], 2.0, &control(1e-10), |_| {}).unwrap();
        assert!((sol.y[0] - (-2.0f64).exp()).abs() < 1e-9);
        assert!((sol.y[1] / 4.0f64.exp() - 1.0).abs() < 1e-9);
        assert_eq!(sol.dy, [-sol.y[0], 2.0 * sol.y[1]]);
    }

    /// Eighth order: the oscillator over ten periods at 1e-12 stays within
    /// 1e-10, in far fewer steps than the 5(4) pair needs.
    #[test]
    fn oscillator_is_accurate_in_few_steps() {
        let t_end = 20.0 * std::f64::consts::PI;
        let c = control(1e-12);
        let sol = integrate(&Oscillator, &[1.0, 0.0], t_end, &c, |_| {}).unwrap();
        assert!((sol.y[0] - 1.0).abs() < 1e-10, "{:?}", sol.y);
        assert!(sol.y[1].abs() < 1e-10, "{:?}", sol.y);
        let five = crate::rk45::integrate(&Oscillator, &[1.0, 0.0], t_end, &c, |_| {}).unwrap();
        assert!(
            3 * sol.stats.evaluations < five.stats.evaluations,
            "dop853 {:?}, dopri5 {:?}",
            sol.stats,
            five.stats
        );
    }

    /// The dense output is 7th order: between steps it agrees with the
    /// solution to about the tolerance, and it meets both ends.
    #[test]
    fn dense_output_between_steps_is_accurate() {
        let mut worst: f64 = 0.0;
        let mut last_end = 0.0;
        let mut steps = 0;
        integrate(&Oscillator, &[1.0, 0.0], 6.0, &control(1e-10), |s| {
            let dense = s.dense::<2>();
            assert_eq!(dense.at(0.0), *s.y0);
            let end = dense.at(1.0);
            assert!((end[0] - s.y1[0]).abs() < 1e-14 && (end[1] - s.y1[1]).abs() < 1e-14);
            for theta in [0.1, 0.25, 0.5, 0.7, 0.9] {
                let t = s.t0 + theta * s.h;
                let y = dense.at(theta);
                worst = worst
                    .max((y[0] - t.cos()).abs())
                    .max((y[1] + t.sin()).abs());
            }
            last_end = s.t0 + s.h;
            steps += 1;
        })
        .unwrap();
        assert!(steps > 3, "{steps} steps");
        assert!(worst < 1e-9, "{worst}");
        assert_eq!(last_end, 6.0);
    }

    /// Hitting the step limit is an error, not a hang.
    #[test]
    fn too_many_steps_is_reported() {
        let c = Control {
            max_steps: 3,
            ..control(1e-12)
        };
        assert!(matches!(
            integrate(&Exp, &[1.0, 1.0], 10.0, &c, |_| {}),
            Err(IntegrationError::TooManySteps(_))
        ));
    }

    /// A system that blows up is reported as divergence, not a panic.
    #[test]
    fn blow_up_is_divergence() {
        struct Blow;
        impl OdeSystem<1> for Blow {
            fn eval(&self, y: &[f64; 1], dy: &mut [f64; 1]) {
                *dy = [y[0] * y[0]];
            }
            fn is_admissible(&self, y: &[f64; 1]) -> bool {
                y[0].is_finite() && y[0] < 1e6
            }
        }
        let c = Control {
            error_dim: 1,
            ..control(1e-8)
        };
        let r = integrate(&Blow, &[1.0], 2.0, &c, |_| {});
        assert!(
            matches!(
                r,
                Err(IntegrationError::Diverged(_) | IntegrationError::StepUnderflow(_))
            ),
            "{r:?}"
        );
    }
}
