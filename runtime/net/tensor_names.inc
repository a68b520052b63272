// Generated from exporter/tensor_names.py by `python3 -m exporter.tensor_names`;
// do not edit. Module name patterns ({field}s filled by TensorName), then the
// suffixes a tensor adds to its module's name.
namespace hydra::tensor_names {

constexpr char kStem[] = "encoder{trunk}.trunk.conv1";
constexpr char kBlockConv[] = "encoder{trunk}.trunk.layer{stage}.{block}.{conv}";
constexpr char kKeypoints[] = "encoder{trunk}.keypoints";
constexpr char kFeature[] = "encoder{trunk}.feature";
constexpr char kLstm[] = "lstm.{layer}";
constexpr char kPostLstm[] = "post_lstm";
constexpr char kMlp[] = "{head}.{index}";
constexpr char kGmmMean[] = "action.mean";
constexpr char kGmmLogits[] = "action.logits";
constexpr char kWaypointStats[] = "waypoint";

constexpr char kWeightSuffix[] = ".weight";
constexpr char kBiasSuffix[] = ".bias";
constexpr char kWeightIhSuffix[] = ".weight_ih";
constexpr char kWeightHhSuffix[] = ".weight_hh";
constexpr char kBiasIhSuffix[] = ".bias_ih";
constexpr char kBiasHhSuffix[] = ".bias_hh";
constexpr char kMeanSuffix[] = ".mean";
constexpr char kStdSuffix[] = ".std";

}  // namespace hydra::tensor_names
