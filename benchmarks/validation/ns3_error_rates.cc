// ns-3.37's error-rate models for the 10 MHz OFDM modes, as desim's tests and tables use them:
//   ./ns3_error_rates nist   -> rate (Mb/s), SINR (dB), bits, chunk success of NistErrorRateModel
//                               (tests/unit/radio_models/data/ns3_nist_chunk_success.txt)
//   ./ns3_error_rates table  -> the same for TableBasedErrorRateModel
//                               (tests/unit/radio_models/data/ns3_table_chunk_success.txt)
//   ./ns3_error_rates log    -> rate, SINR, ln success per bit of TableBasedErrorRateModel for 1910- and
//                               24-bit chunks, SINR -5..30 dB (radio_models/ns3_table_log_success_per_bit.txt)
//   apt-get install libns3-dev libgsl-dev
//   g++ -std=c++17 ns3_error_rates.cc -o ns3_error_rates $(pkg-config --cflags --libs ns3-core ns3-wifi)
#include "ns3/core-module.h"
#include "ns3/wifi-module.h"
#include <cmath>
#include <cstdio>
#include <string>
using namespace ns3;

static double Success(Ptr<ErrorRateModel> m, WifiMode mode, double snr_db, int bits) {
  WifiTxVector tx;
  tx.SetMode(mode);
  tx.SetChannelWidth(10);
  return m->GetChunkSuccessRate(mode, tx, std::pow(10.0, snr_db / 10.0), bits);
}

static double LogPerBit(double p, int bits) { return p > 0 ? std::log(p) / bits : -1e300; }

int main(int argc, char** argv) {
  std::string what = argc > 1 ? argv[1] : "nist";
  Ptr<ErrorRateModel> m = what == "nist" ? Ptr<ErrorRateModel>(CreateObject<NistErrorRateModel>())
                                         : Ptr<ErrorRateModel>(CreateObject<TableBasedErrorRateModel>());
  const char* modes[] = {"OfdmRate3MbpsBW10MHz", "OfdmRate4_5MbpsBW10MHz", "OfdmRate6MbpsBW10MHz",
                         "OfdmRate9MbpsBW10MHz", "OfdmRate12MbpsBW10MHz", "OfdmRate18MbpsBW10MHz",
                         "OfdmRate24MbpsBW10MHz", "OfdmRate27MbpsBW10MHz"};
  double rates[] = {3, 4.5, 6, 9, 12, 18, 24, 27};
  for (int i = 0; i < 8; i++) {
    WifiMode mode(modes[i]);
    if (what == "log") {
      for (int k = 0; k <= 700; k++) {
        double snr_db = -5.0 + 0.05 * k;
        printf("%g %.2f %.17g %.17g\n", rates[i], snr_db, LogPerBit(Success(m, mode, snr_db, 1910), 1910),
               LogPerBit(Success(m, mode, snr_db, 24), 24));
      }
      continue;
    }
    for (double snr_db = -2.0; snr_db <= 26.0; snr_db += 0.5) {
      for (int bits : {24, 500, 1910}) {
        printf("%g %g %d %.17g\n", rates[i], snr_db, bits, Success(m, mode, snr_db, bits));
      }
    }
  }
  return 0;
}
