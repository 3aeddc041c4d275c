//! The vertex kernel's table path for binary fields against its pair path: the same
//! volume given once as a 0/1 indicator (tables) and once as gray values 0.0/1.0 (pairs).

use approx::assert_abs_diff_eq;
use luz_normals::{Field, Gman, Sobel};
use luz_surface::{BinaryVolume, Connectivity, Volume, track};
use ndarray::Array3;
use proptest::prelude::*;

fn random_volume(n: usize, bits: &[bool]) -> BinaryVolume {
    Volume::new(Array3::from_shape_vec((n, n, n), bits.to_vec()).unwrap()).unwrap()
}

fn table_equals_pairs(volume: &BinaryVolume) {
    let mesh = track(volume, Connectivity::Six).unwrap();
    let dims = volume.dims();
    let ones: Vec<f32> = volume
        .as_slice()
        .iter()
        .map(|&b| f32::from(u8::from(b)))
        .collect();
    let gray = Field::Gray {
        data: &ones,
        lo: 0.0,
        scale: 1.0,
    };
    for kernel in [
        Gman::thesis().unwrap().kernel().clone(),
        Gman::with_alpha(80.0).unwrap().kernel().clone(),
        Sobel::trilinear().kernel().clone(),
        Sobel::tricubic().kernel().clone(),
    ] {
        let by_table = kernel
            .gradients(Field::Binary(volume.as_slice()), dims, &mesh)
            .unwrap();
        let by_pairs = kernel.gradients(gray, dims, &mesh).unwrap();
        let scale = kernel.total_weight();
        for (t, p) in by_table.iter().zip(&by_pairs) {
            assert_abs_diff_eq!(t.x, p.x, epsilon = 1e-13 * scale);
            assert_abs_diff_eq!(t.y, p.y, epsilon = 1e-13 * scale);
            assert_abs_diff_eq!(t.z, p.z, epsilon = 1e-13 * scale);
        }
    }
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(12))]
    /// Random 0/1 volumes: vertices deep inside (tables), near the border (checked pairs)
    /// and every bit pattern a row can show.
    #[test]
    fn table_path_equals_pair_path_on_random_volumes(
        bits in proptest::collection::vec(proptest::bool::weighted(0.4), 24 * 24 * 24)
    ) {
        table_equals_pairs(&random_volume(24, &bits));
    }
}

#[test]
fn table_path_equals_pair_path_on_a_ball() {
    let n = 33;
    let c = 16.0;
    let bits: Vec<bool> = (0..n * n * n)
        .map(|i| {
            let (x, y, z) = ((i % n) as f64, ((i / n) % n) as f64, (i / (n * n)) as f64);
            (x - c).powi(2) + (y - c).powi(2) + (z - c).powi(2) <= 11.3f64.powi(2)
        })
        .collect();
    table_equals_pairs(&random_volume(n, &bits));
}
