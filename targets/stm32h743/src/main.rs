//! tauforge on a real chip: STM32H743 (Cortex-M7, double-precision FPU),
//! scalar f64. A 1 kHz TIM2 interrupt reads the sensors, runs the emitted
//! humanoid38 `controller::step`, writes the torques and counts missed
//! deadlines; the idle loop logs the counts once a second over defmt/RTT.
//!
//! Nothing here has run: it needs the board and a probe (README.md). The
//! tested path for the emitted code is the QEMU boards (targets/README.md).
#![no_std]
#![no_main]

use defmt_rtt as _;
use panic_probe as _;

/// The generated module (build.rs writes it with the real generator).
#[allow(clippy::all, dead_code, unused)]
mod dynamics {
    include!(concat!(env!("OUT_DIR"), "/humanoid38.rs"));
}

mod io;

/// Core clock after reset: the 64 MHz HSI, no PLL. A board that sets up the
/// PLL (up to 480 MHz on revision V) must change this; the timer's prescaler
/// and the deadline in cycles follow from it.
pub const CORE_HZ: u32 = 64_000_000;
/// TIM2's kernel clock: APB1 timer clock = the core clock at reset (all bus
/// prescalers 1, RM0433 section 8.7.6 / figure 52).
pub const TIM2_HZ: u32 = CORE_HZ;
/// Control rate: the controller's design `dt = 0.001` s (examples/humanoid38.toml).
pub const TICK_HZ: u32 = 1_000;
/// The deadline of one tick in core cycles (DWT CYCCNT counts core cycles).
pub const PERIOD_CYCLES: u32 = CORE_HZ / TICK_HZ;

/// What the tick counts; the idle loop logs it.
#[derive(Clone, Copy, defmt::Format)]
pub struct Stats {
    /// Ticks run.
    pub ticks: u32,
    /// Ticks whose own run (read, step, write) took longer than one period.
    pub over_budget: u32,
    /// Ticks that ended after the next timer update had already fired:
    /// the next tick starts late (a missed deadline seen by the timer).
    pub overruns: u32,
    /// Ticks that started more than 1.5 periods after the previous one (an
    /// update event was lost while a higher-priority interrupt or a long
    /// critical section held the core); each counts the periods skipped.
    pub skipped: u32,
    /// Longest tick, core cycles.
    pub worst_cycles: u32,
    /// Last tick, core cycles.
    pub last_cycles: u32,
    /// Ticks by outcome: ok, saturated, safe torque off (input), safe
    /// torque off (output), error (unknown set), no sensor reading.
    pub status: [u32; 6],
}

#[rtic::app(device = stm32h7::stm32h743v, peripherals = true)]
mod app {
    use crate::dynamics::controller::{self, Status, NU};
    use crate::dynamics::{NQ, NV};
    use crate::io::{Actuators, Measurement, NoActuators, NominalPose, Sensors};
    use crate::{Stats, PERIOD_CYCLES, TICK_HZ, TIM2_HZ};
    use cortex_m::peripheral::DWT;
    use stm32h7::stm32h743v::TIM2;

    #[shared]
    struct Shared {
        stats: Stats,
    }

    #[local]
    struct Local {
        tim2: TIM2,
        sensors: NominalPose,
        actuators: NoActuators,
        m: Measurement,
        tau: [f64; NU],
        last_start: Option<u32>,
    }

    #[init]
    fn init(cx: init::Context) -> (Shared, Local) {
        let mut core = cx.core;
        // The gain tables are in flash: with the caches off every K·x load
        // waits on the flash (RM0433 section 4.3.8: wait states at 64 MHz+).
        core.SCB.enable_icache();
        core.SCB.enable_dcache(&mut core.CPUID);
        // The cycle counter that times each tick. The Cortex-M7 of the
        // STM32F7/H7 locks the DWT after a power cycle (lock access register):
        // without the unlock, enabling CYCCNT is ignored and every tick reads 0.
        core.DCB.enable_trace();
        DWT::unlock();
        core.DWT.enable_cycle_counter();
        if !DWT::has_cycle_counter() {
            defmt::warn!("no DWT cycle counter: tick times and over_budget stay 0");
        }

        let dp = cx.device;
        // Keep the debug port alive through WFI in idle (probe-rs, RTT).
        dp.DBGMCU
            .cr()
            .modify(|_, w| w.dbgsleep_d1().set_bit().d3dbgcken().set_bit());
        dp.RCC.apb1lenr().modify(|_, w| w.tim2en().set_bit());
        let tim2 = dp.TIM2;
        // 1 MHz counter, update event every 1000 counts: 1 kHz.
        tim2.psc().write(|w| w.psc().set((TIM2_HZ / 1_000_000 - 1) as u16));
        tim2.arr().write(|w| w.arr().set(1_000_000 / TICK_HZ - 1));
        tim2.egr().write(|w| w.ug().set_bit()); // load PSC/ARR now
        tim2.sr().write(|w| w.uif().clear_bit());
        tim2.dier().write(|w| w.uie().set_bit());
        tim2.cr1().write(|w| w.cen().set_bit());

        defmt::info!(
            "tauforge stm32h743: humanoid38 controller, NQ={} NV={} NU={}, {} entries, {} Hz, deadline {} cycles",
            NQ,
            NV,
            NU,
            controller::N_ENTRIES,
            TICK_HZ,
            PERIOD_CYCLES
        );
        let stats = Stats {
            ticks: 0,
            over_budget: 0,
            overruns: 0,
            skipped: 0,
            worst_cycles: 0,
            last_cycles: 0,
            status: [0; 6],
        };
        let m = Measurement {
            set: 0,
            schedule: 0.0,
            q: [0.0; NQ],
            v: [0.0; NV],
        };
        (
            Shared { stats },
            Local {
                tim2,
                sensors: NominalPose,
                actuators: NoActuators,
                m,
                tau: [0.0; NU],
                last_start: None,
            },
        )
    }

    /// Logs the counts about once a second; sleeps otherwise.
    #[idle(shared = [stats])]
    fn idle(mut cx: idle::Context) -> ! {
        let mut next = TICK_HZ;
        loop {
            let s = cx.shared.stats.lock(|s| *s);
            if s.ticks >= next {
                next = s.ticks.saturating_add(TICK_HZ);
                defmt::info!("{}", s);
            }
            cortex_m::asm::wfi();
        }
    }

    /// The control tick, on every TIM2 update (1 kHz).
    #[task(binds = TIM2, priority = 2, shared = [stats], local = [tim2, sensors, actuators, m, tau, last_start])]
    fn tick(mut cx: tick::Context) {
        let start = DWT::cycle_count();
        let l = cx.local;
        l.tim2.sr().write(|w| w.uif().clear_bit());

        let skipped = match l.last_start.replace(start) {
            Some(prev) => {
                let gap = start.wrapping_sub(prev);
                if gap > PERIOD_CYCLES + PERIOD_CYCLES / 2 {
                    (gap + PERIOD_CYCLES / 2) / PERIOD_CYCLES - 1
                } else {
                    0
                }
            }
            None => 0,
        };

        let outcome = if l.sensors.read(l.m) {
            match controller::step(l.m.set, l.m.schedule, &l.m.q, &l.m.v, l.tau) {
                Ok(Status::Ok) => 0,
                Ok(Status::Saturated) => 1,
                Ok(Status::SafeTorqueOffInput) => 2,
                Ok(Status::SafeTorqueOffOutput) => 3,
                Err(_) => 4,
            }
        } else {
            *l.tau = [0.0; NU];
            5
        };
        l.actuators.write(l.tau);

        let cycles = DWT::cycle_count().wrapping_sub(start);
        let overrun = l.tim2.sr().read().uif().bit_is_set();
        cx.shared.stats.lock(|s| {
            s.ticks = s.ticks.wrapping_add(1);
            s.last_cycles = cycles;
            s.worst_cycles = s.worst_cycles.max(cycles);
            s.over_budget += u32::from(cycles > PERIOD_CYCLES);
            s.overruns += u32::from(overrun);
            s.skipped = s.skipped.saturating_add(skipped);
            if let Some(c) = s.status.get_mut(outcome) {
                *c = c.wrapping_add(1);
            }
        });
    }
}
