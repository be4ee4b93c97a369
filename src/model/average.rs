//! Weight averaging: the element-wise mean of networks of one architecture (a "model soup",
//! Wortsman et al. 2022, "Model soups: averaging weights of multiple fine-tuned models improves
//! accuracy without increasing inference time"). Fine-tunes of one network stay in one basin of
//! the loss, so their mean is a network too, often better than each; it costs nothing at
//! inference. The mean of mirror-equivariant weights is mirror-equivariant (the projection of
//! [`super::mirror`] is linear). `pretrained/MODEL_CARD.md` records what it bought.

use burn::module::{Module, ModuleMapper, ModuleVisitor, Param};
use burn::tensor::{Tensor, TensorData};

use super::unet::UNet;

/// Every float parameter of a network, in the module's traversal order.
struct Collect(Vec<TensorData>);

impl ModuleVisitor for Collect {
    fn visit_float<const D: usize>(&mut self, param: &Param<Tensor<D>>) {
        self.0.push(param.val().into_data().convert::<f32>());
    }
}

/// Replaces the float parameters, in traversal order, by `values`.
struct Replace(std::vec::IntoIter<TensorData>);

impl ModuleMapper for Replace {
    fn map_float<const D: usize>(&mut self, param: Param<Tensor<D>>) -> Param<Tensor<D>> {
        let data = self.0.next().expect("one value per parameter (checked by `average`)");
        param.map(|t| Tensor::from_data(data, &t.device()))
    }
}

fn parameters(model: &UNet) -> Vec<TensorData> {
    let mut c = Collect(Vec::new());
    model.visit(&mut c);
    c.0
}

/// The element-wise mean of `models`, which must have one architecture (the same parameters
/// with the same shapes); an error names the first difference.
pub fn average(models: &[UNet]) -> Result<UNet, String> {
    let (first, rest) = models.split_first().ok_or("nothing to average: no networks")?;
    let mut sums: Vec<(Vec<usize>, Vec<f32>)> =
        parameters(first).into_iter().map(|d| (d.shape().to_vec(), d.try_to_vec::<f32>().expect("f32 after convert"))).collect();
    for (k, model) in rest.iter().enumerate() {
        let params = parameters(model);
        if params.len() != sums.len() {
            return Err(format!("network {} has {} parameter tensors, network 1 has {}", k + 2, params.len(), sums.len()));
        }
        for (j, (d, (shape, sum))) in params.into_iter().zip(sums.iter_mut()).enumerate() {
            if d.shape().to_vec() != *shape {
                return Err(format!("network {}'s parameter {j} has shape {:?}, network 1's {shape:?}", k + 2, d.shape()));
            }
            for (s, v) in sum.iter_mut().zip(d.try_to_vec::<f32>().expect("f32 after convert")) {
                *s += v;
            }
        }
    }
    let n = models.len() as f32;
    let means = sums.into_iter().map(|(shape, sum)| TensorData::new(sum.into_iter().map(|s| s / n).collect::<Vec<f32>>(), shape));
    Ok(first.clone().map(&mut Replace(means.collect::<Vec<_>>().into_iter())))
}
