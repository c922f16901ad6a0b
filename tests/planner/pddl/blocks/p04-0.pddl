; IPC-2000 blocks probBLOCKS-4-0.
(define (problem blocks-4-0)
  (:domain blocks)
  (:objects d b a c)
  (:init (clear c) (clear a) (clear b) (clear d) (ontable c) (ontable a) (ontable b)
         (ontable d) (handempty))
  (:goal (and (on d c) (on c b) (on b a))))
