//! Which core this is, from CPUID (vendor, family, model, features), and how many f32
//! lane operations per cycle its vector units issue at each kernel width — or the core
//! named by `brswarm bench --core`.
//!
//! The table counts the vector execution ports that take FP/integer SIMD operations at
//! full width (the kernel's mix: FMA, add, mul, compare, blend, integer hash), from the
//! vendors' optimisation manuals and the public microarchitecture tables (Agner Fog,
//! uops.info):
//! - AMD Zen 1/Zen+ (family 0x17, model < 0x30): four 128-bit FP pipes — a 256-bit
//!   operation takes two, so 16 f32 lanes per cycle;
//! - Zen 2 (0x17, model ≥ 0x30) and Zen 3 (0x19 without AVX-512): four 256-bit pipes, 32;
//! - Zen 4 (0x19 with AVX-512): four 256-bit pipes, 512-bit operations double-pumped: 32
//!   at either width;
//! - Zen 5 (0x1A): four 512-bit pipes: 32 at 256 bits, 64 at 512;
//! - Intel server cores with two 512-bit FMA units (Skylake-SP … Granite Rapids): three
//!   vector ports at 256 bits (24 lanes), two at 512 bits (port 0+1 fused and port 5: 32);
//! - Intel client cores: three 256-bit vector ports (24); AVX-512 client cores (Ice,
//!   Tiger, Rocket Lake) one 512-bit FP unit (16).
//!
//! A hypervisor may report another model than the silicon's (this project's CI VMs show
//! "family 6 model 167", a Rocket Lake client id, with AMX and AVX512-FP16, which only
//! Sapphire Rapids-class servers have); the features then decide, and the bench says so.

use serde::Serialize;

/// What a core issues per cycle.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct CoreModel {
    /// Short name, as `--core` takes it (`zen3`, `intel-server-avx512`, …).
    pub name: String,
    /// Vendor string (CPUID leaf 0), or "given" for `--core`.
    pub vendor: String,
    /// Display family and model (CPUID leaf 1), if read.
    pub family_model: Option<(u32, u32)>,
    /// f32 lane operations per cycle at 256 bits (AVX2 kernel).
    pub lanes_per_cycle_256: f64,
    /// f32 lane operations per cycle at 512 bits (AVX-512 kernel), 0 without AVX-512.
    pub lanes_per_cycle_512: f64,
    /// f32 lane operations per cycle of the scalar kernel's SSE2 code (128 bits).
    pub lanes_per_cycle_128: f64,
    /// How the model was chosen.
    pub how: String,
}

/// The cores `--core` knows: (name, lanes/cycle at 128, 256, 512 bits, description).
pub const CORES: &[(&str, f64, f64, f64, &str)] = &[
    ("zen1", 16.0, 16.0, 0.0, "AMD Zen 1/Zen+: 4 x 128-bit FP pipes"),
    ("zen2", 16.0, 32.0, 0.0, "AMD Zen 2: 4 x 256-bit FP pipes"),
    ("zen3", 16.0, 32.0, 0.0, "AMD Zen 3: 4 x 256-bit FP pipes"),
    ("zen4", 16.0, 32.0, 32.0, "AMD Zen 4: 4 x 256-bit pipes, 512-bit double-pumped"),
    ("zen5", 16.0, 32.0, 64.0, "AMD Zen 5: 4 x 512-bit pipes"),
    (
        "intel-server-avx512",
        12.0,
        24.0,
        32.0,
        "Intel server core, 2 x 512-bit FMA: 3 vector ports at 256 bits, 2 at 512",
    ),
    ("intel-client", 12.0, 24.0, 0.0, "Intel client core: 3 x 256-bit vector ports"),
    ("intel-client-avx512", 12.0, 24.0, 16.0, "Intel client core with AVX-512: 3 x 256-bit ports, 1 x 512-bit FP unit"),
];

impl CoreModel {
    /// The core named `name` (one of [`CORES`]).
    pub fn named(name: &str) -> Result<Self, String> {
        let Some(&(n, l128, l256, l512, what)) = CORES.iter().find(|c| c.0 == name) else {
            let names: Vec<&str> = CORES.iter().map(|c| c.0).collect();
            return Err(format!("unknown core {name:?}: expected one of {}", names.join(", ")));
        };
        Ok(Self {
            name: n.into(),
            vendor: "given".into(),
            family_model: None,
            lanes_per_cycle_256: l256,
            lanes_per_cycle_512: l512,
            lanes_per_cycle_128: l128,
            how: format!("--core {n}: {what}"),
        })
    }

    /// The core of this CPU, from CPUID.
    pub fn detect() -> Self {
        let id = cpuid();
        let avx512 = has("avx512f");
        let amx = has("amx_tile");
        let (name, how) = match (id.vendor.as_str(), id.family, id.model) {
            ("AuthenticAMD", 0x17, m) if m < 0x30 => ("zen1", "family 0x17 model < 0x30".to_string()),
            ("AuthenticAMD", 0x17, _) => ("zen2", "family 0x17 model >= 0x30".to_string()),
            ("AuthenticAMD", 0x19, _) if avx512 => ("zen4", "family 0x19 with AVX-512".to_string()),
            ("AuthenticAMD", 0x19, _) => ("zen3", "family 0x19 without AVX-512".to_string()),
            ("AuthenticAMD", f, _) if f >= 0x1A => ("zen5", format!("family {f:#x}")),
            ("GenuineIntel", 6, m) => intel(m, avx512, amx),
            (v, f, m) => (
                if avx512 { "intel-server-avx512" } else { "intel-client" },
                format!("unknown {v} family {f:#x} model {m:#x}: taken from the features"),
            ),
        };
        let mut model = Self::named(name).expect("the table has every name detect returns");
        model.vendor = id.vendor;
        model.family_model = Some((id.family, id.model));
        model.how =
            format!("CPUID {} family {:#x} model {} ({:#x}): {how}", model.vendor, id.family, id.model, id.model);
        model
    }

    /// f32 lane operations per cycle of `kernel`.
    pub fn lanes_per_cycle(&self, kernel: brswarm_game::Kernel) -> f64 {
        match kernel {
            brswarm_game::Kernel::Scalar => self.lanes_per_cycle_128,
            brswarm_game::Kernel::Avx2 => self.lanes_per_cycle_256,
            brswarm_game::Kernel::Avx512 => self.lanes_per_cycle_512,
        }
    }
}

fn intel(model: u32, avx512: bool, amx: bool) -> (&'static str, String) {
    // server models with two 512-bit FMA units: SKX/CLX/CPX 0x55, ICX 0x6A/0x6C,
    // SPR 0x8F, EMR 0xCF, GNR 0xAD/0xAE
    const SERVER: [u32; 7] = [0x55, 0x6A, 0x6C, 0x8F, 0xCF, 0xAD, 0xAE];
    if SERVER.contains(&model) {
        return ("intel-server-avx512", format!("server model {model:#x}"));
    }
    if amx {
        return (
            "intel-server-avx512",
            format!(
                "model {model:#x} is not a server id, but AMX is present, which only Sapphire Rapids-class servers have (a hypervisor-masked model): taken as a server core"
            ),
        );
    }
    if avx512 {
        ("intel-client-avx512", format!("model {model:#x} with AVX-512 (client)"))
    } else {
        ("intel-client", format!("model {model:#x} without AVX-512"))
    }
}

fn has(feature: &str) -> bool {
    // std's detection covers the vector features; AMX is read from /proc/cpuinfo (the
    // kernel also reports whether the OS enabled it)
    #[cfg(target_arch = "x86_64")]
    {
        match feature {
            "avx512f" => return std::arch::is_x86_feature_detected!("avx512f"),
            "avx2" => return std::arch::is_x86_feature_detected!("avx2"),
            "fma" => return std::arch::is_x86_feature_detected!("fma"),
            _ => {}
        }
    }
    std::fs::read_to_string("/proc/cpuinfo")
        .ok()
        .and_then(|s| s.lines().find(|l| l.starts_with("flags")).map(|l| l.split_whitespace().any(|f| f == feature)))
        .unwrap_or(false)
}

struct CpuId {
    vendor: String,
    family: u32,
    model: u32,
}

fn cpuid() -> CpuId {
    #[cfg(target_arch = "x86_64")]
    {
        use std::arch::x86_64::__cpuid;
        // CPUID exists on every x86-64 CPU; leaves 0 and 1 always exist
        let (l0, l1) = (__cpuid(0), __cpuid(1));
        let mut v = Vec::with_capacity(12);
        for r in [l0.ebx, l0.edx, l0.ecx] {
            v.extend_from_slice(&r.to_le_bytes());
        }
        let base_family = (l1.eax >> 8) & 0xF;
        let family = if base_family == 0xF { base_family + ((l1.eax >> 20) & 0xFF) } else { base_family };
        let base_model = (l1.eax >> 4) & 0xF;
        let model = if base_family == 0x6 || base_family == 0xF {
            base_model | (((l1.eax >> 16) & 0xF) << 4)
        } else {
            base_model
        };
        CpuId { vendor: String::from_utf8_lossy(&v).into_owned(), family, model }
    }
    #[cfg(not(target_arch = "x86_64"))]
    CpuId { vendor: "unknown".into(), family: 0, model: 0 }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_named_core_is_known_and_a_wrong_name_is_refused() {
        for c in CORES {
            let m = CoreModel::named(c.0).unwrap();
            assert!(m.lanes_per_cycle_256 >= 16.0, "{}", c.0);
        }
        let e = CoreModel::named("pentium").unwrap_err();
        assert!(e.contains("zen3") && e.contains("pentium"), "{e}");
    }

    #[test]
    fn detection_reads_a_vendor_and_a_model() {
        let m = CoreModel::detect();
        assert!(CORES.iter().any(|c| c.0 == m.name));
        #[cfg(target_arch = "x86_64")]
        assert!(m.vendor == "GenuineIntel" || m.vendor == "AuthenticAMD" || !m.vendor.is_empty());
    }

    #[test]
    fn intel_ids_map_to_their_class() {
        assert_eq!(intel(0x8F, true, true).0, "intel-server-avx512");
        assert_eq!(intel(0xA7, true, true).0, "intel-server-avx512"); // masked model, AMX
        assert_eq!(intel(0xA7, true, false).0, "intel-client-avx512");
        assert_eq!(intel(0x97, false, false).0, "intel-client");
    }
}
