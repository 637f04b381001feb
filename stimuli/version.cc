// placeholder translation unit until the stimuli sources land.
namespace relief {}
