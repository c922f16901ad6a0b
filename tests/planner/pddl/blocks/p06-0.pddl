; IPC-2000 blocks probBLOCKS-6-0.
(define (problem blocks-6-0)
  (:domain blocks)
  (:objects e a b c f d)
  (:init (clear b) (clear a) (ontable f) (ontable c) (on b e) (on e d) (on d f) (on a c)
         (handempty))
  (:goal (and (on e f) (on f c) (on c b) (on b a) (on a d))))
